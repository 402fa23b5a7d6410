#include "worker/scene/insertion.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "worker/scene/json_reader.h"

namespace dem::scene {
namespace {

// Uniform double in [0, 1) from the top 53 bits (the same on every standard library, unlike
// std::uniform_real_distribution).
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform random rotation (Shoemake, "Uniform random rotations", Graphics Gems III, 1992).
Eigen::Quaterniond RandomRotation(std::mt19937_64& rng) {
  const double u1 = Uniform(rng), u2 = 2 * M_PI * Uniform(rng), u3 = 2 * M_PI * Uniform(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(u3), a * std::sin(u2), a * std::cos(u2), b * std::sin(u3));
}

Eigen::Vector3d ToEigen(Vec3 v) { return {v.x, v.y, v.z}; }

}  // namespace

void BodyPlacer::AddObstacle(const Eigen::Vector3d& center, double bounding_radius) {
  const Cell c = CellOf(center);
  grid_[Key(c.i, c.j, c.k)].push_back(static_cast<int>(centers_.size()));
  centers_.push_back(center);
  radii_.push_back(bounding_radius);
}

BodyPlacer::BodyPlacer(std::vector<WallPrimitive> walls, double max_bounding_radius)
    : walls_(std::move(walls)), cell_(std::max(2.0 * max_bounding_radius, 1e-12)) {
  for (const WallPrimitive& p : walls_) {
    Eigen::Vector3d lo, hi;
    if (p.kind == PrimitiveKind::kRectangle) {
      const Eigen::Vector3d c = ToEigen(p.a), u = ToEigen(p.b).cwiseAbs(),
                            v = ToEigen(p.c).cwiseAbs();
      lo = c - u - v;
      hi = c + u + v;
    } else if (p.kind == PrimitiveKind::kTriangle) {
      const Eigen::Vector3d a = ToEigen(p.a), b = ToEigen(p.b), c = ToEigen(p.c);
      lo = a.cwiseMin(b).cwiseMin(c);
      hi = a.cwiseMax(b).cwiseMax(c);
    } else {
      lo = hi = Eigen::Vector3d::Zero();  // planes are tested exactly
    }
    wall_lo_.push_back(lo);
    wall_hi_.push_back(hi);
  }
  // Many primitives (a terrain's or an STL's triangles): a grid of them, cells as large as
  // the typical primitive, so that a body meets the few near it instead of every one.
  std::vector<double> extents;
  for (size_t w = 0; w < walls_.size(); ++w)
    if (walls_[w].kind != PrimitiveKind::kPlane)
      extents.push_back((wall_hi_[w] - wall_lo_[w]).maxCoeff());
  if (extents.size() <= 64) return;
  std::nth_element(extents.begin(), extents.begin() + extents.size() / 2, extents.end());
  wall_cell_ = std::max(cell_, extents[extents.size() / 2]);
  wall_stamp_.assign(walls_.size(), 0);
  for (size_t w = 0; w < walls_.size(); ++w) {
    if (walls_[w].kind == PrimitiveKind::kPlane) {
      wall_linear_.push_back(static_cast<int>(w));
      continue;
    }
    const Eigen::Vector3d lo = (wall_lo_[w] / wall_cell_).array().floor();
    const Eigen::Vector3d hi = (wall_hi_[w] / wall_cell_).array().floor();
    const Eigen::Vector3d span = hi - lo + Eigen::Vector3d::Ones();
    if (!(span.prod() <= 512)) {  // a large rectangle, a long sliver: tested every time
      wall_linear_.push_back(static_cast<int>(w));
      continue;
    }
    for (int64_t i = static_cast<int64_t>(lo.x()); i <= static_cast<int64_t>(hi.x()); ++i)
      for (int64_t j = static_cast<int64_t>(lo.y()); j <= static_cast<int64_t>(hi.y()); ++j)
        for (int64_t k = static_cast<int64_t>(lo.z()); k <= static_cast<int64_t>(hi.z()); ++k)
          wall_grid_[Key(i, j, k)].push_back(static_cast<int>(w));
  }
}

BodyPlacer::Cell BodyPlacer::CellOf(const Eigen::Vector3d& x) const {
  return {static_cast<int64_t>(std::floor(x.x() / cell_)),
          static_cast<int64_t>(std::floor(x.y() / cell_)),
          static_cast<int64_t>(std::floor(x.z() / cell_))};
}

// Two cells may share a key; that only costs extra exact distance tests, never correctness.
uint64_t BodyPlacer::Key(int64_t i, int64_t j, int64_t k) {
  return static_cast<uint64_t>(i) * 73856093ULL ^ static_cast<uint64_t>(j) * 19349663ULL ^
         static_cast<uint64_t>(k) * 83492791ULL;
}

bool BodyPlacer::ClearOfBodies(const Eigen::Vector3d& x, double radius, double gap) const {
  // x and its images one period away on each periodic axis (9 on two axes).
  return periodic_.ForEachShift([&](double dx, double dy, double dz) {
    return ClearOfBodiesAt(x + Eigen::Vector3d(dx, dy, dz), radius, gap);
  });
}

bool BodyPlacer::ClearOfBodiesAt(const Eigen::Vector3d& x, double radius, double gap) const {
  const Cell c = CellOf(x);
  for (int64_t di = -1; di <= 1; ++di) {
    for (int64_t dj = -1; dj <= 1; ++dj) {
      for (int64_t dk = -1; dk <= 1; ++dk) {
        const auto it = grid_.find(Key(c.i + di, c.j + dj, c.k + dk));
        if (it == grid_.end()) continue;
        for (int b : it->second) {
          const double d = radius + radii_[b] + gap;
          if ((centers_[b] - x).squaredNorm() < d * d) return false;
        }
      }
    }
  }
  return true;
}

bool BodyPlacer::ClearOfWall(size_t w, const std::vector<Eigen::Vector3d>& centers,
                             const std::vector<double>& radii, double bounding_radius,
                             const Eigen::Vector3d& com, double gap) const {
  const WallPrimitive& p = walls_[w];
  if (p.kind != PrimitiveKind::kPlane) {
    // Skip primitives whose box the bounding sphere cannot reach.
    const double reach = bounding_radius + gap;
    if ((com.array() + reach < wall_lo_[w].array()).any() ||
        (com.array() - reach > wall_hi_[w].array()).any())
      return true;
  }
  for (size_t s = 0; s < centers.size(); ++s) {
    const Vec3 x{centers[s].x(), centers[s].y(), centers[s].z()};
    const double need = radii[s] + gap;
    if (p.kind == PrimitiveKind::kPlane) {
      if (Dot(x - p.a, p.n) < need) return false;
    } else {
      TriangleFeature feature;
      const Vec3 q = ClosestPoint(p, Vec3{}, x, &feature);
      if (Norm2(x - q) < need * need) return false;
    }
  }
  return true;
}

bool BodyPlacer::ClearOfWalls(const std::vector<Eigen::Vector3d>& centers,
                              const std::vector<double>& radii, double bounding_radius,
                              const Eigen::Vector3d& com, double gap) const {
  if (wall_stamp_.empty()) {
    for (size_t w = 0; w < walls_.size(); ++w)
      if (!ClearOfWall(w, centers, radii, bounding_radius, com, gap)) return false;
    return true;
  }
  for (int w : wall_linear_)
    if (!ClearOfWall(w, centers, radii, bounding_radius, com, gap)) return false;
  // The grid's cells the bounding sphere reaches; each primitive tested once.
  if (++stamp_ == 0) {
    std::fill(wall_stamp_.begin(), wall_stamp_.end(), 0);
    stamp_ = 1;
  }
  const double reach = bounding_radius + gap;
  const Eigen::Vector3d lo = ((com.array() - reach) / wall_cell_).floor();
  const Eigen::Vector3d hi = ((com.array() + reach) / wall_cell_).floor();
  for (int64_t i = static_cast<int64_t>(lo.x()); i <= static_cast<int64_t>(hi.x()); ++i)
    for (int64_t j = static_cast<int64_t>(lo.y()); j <= static_cast<int64_t>(hi.y()); ++j)
      for (int64_t k = static_cast<int64_t>(lo.z()); k <= static_cast<int64_t>(hi.z()); ++k) {
        const auto it = wall_grid_.find(Key(i, j, k));
        if (it == wall_grid_.end()) continue;
        for (int w : it->second) {
          if (wall_stamp_[w] == stamp_) continue;
          wall_stamp_[w] = stamp_;
          if (!ClearOfWall(w, centers, radii, bounding_radius, com, gap)) return false;
        }
      }
  return true;
}

Status BodyPlacer::Place(const PlacementRequest& req, std::vector<BodyInit>* out,
                         PlacementReport* report) {
  *report = PlacementReport{};
  // How many bodies of each shape: the count, or the whole number closest to each share of
  // the mass (so each shape's mass is within half a body of its target).
  std::vector<int> order;
  for (size_t s = 0; s < req.shapes.size(); ++s) {
    long n = req.count;
    if (req.shapes[s].count >= 0) {
      n = req.shapes[s].count;
      if (static_cast<double>(order.size()) + static_cast<double>(n) > 1e8)
        return Status::InvalidArgument(req.name + ": more than 1e8 bodies in one placement");
      if (req.count == 0) report->target_mass = req.mass;
    } else if (req.count == 0) {
      const double m = req.shapes[s].clump->props.mass;
      // In double first: lround of a count past a long's range (mass 1e300) is undefined
      // and came back negative, past the limit's check.
      const double want = req.shapes[s].mass_fraction * req.mass / m;
      report->target_mass = req.mass;
      if (!(want <= 1e8)) {
        return Status::InvalidArgument(req.name + ": mass " + FormatNumber(req.mass) +
                                       " kg needs more than 1e8 bodies");
      }
      n = std::lround(want);
    }
    order.insert(order.end(), n, static_cast<int>(s));
  }
  if (order.empty()) {
    return Status::InvalidArgument(req.name + ": mass " + FormatNumber(req.mass) +
                                   " kg is less than half of one body (" +
                                   FormatNumber(req.shapes[0].clump->props.mass) + " kg)");
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return req.shapes[a].clump->bounding_radius > req.shapes[b].clump->bounding_radius;
  });
  std::mt19937_64 rng(req.seed);
  // Lattice packing: per shape, the sites of a simple cubic lattice of pitch (bounding
  // diameter + gap) centred in the region, shuffled; each body takes the next site that is
  // clear of bodies already placed (bigger ones first, from their own lattice) and of walls.
  std::vector<std::vector<Eigen::Vector3d>> sites(req.shapes.size());
  std::vector<size_t> next_site(req.shapes.size(), 0);
  if (req.lattice) {
    for (size_t sh = 0; sh < req.shapes.size(); ++sh) {
      const double r = req.shapes[sh].clump->bounding_radius;
      // (A hair over the spacing the overlap test asks for: neighbouring sites computed from
      // `start` would otherwise fall short of it by rounding, and half of them be refused.)
      const double pitch = (2 * r + req.min_gap) * (1 + 1e-9);
      long n[3];
      double start[3];
      for (int i = 0; i < 3; ++i) {
        const double span = (req.hi[i] - req.lo[i]) - 2 * (r + req.min_gap);
        n[i] = span >= 0 ? static_cast<long>(std::floor(span / pitch)) + 1 : 0;
        start[i] = 0.5 * (req.lo[i] + req.hi[i]) - 0.5 * (n[i] - 1) * pitch;
      }
      if (static_cast<double>(n[0]) * n[1] * n[2] > 4e8) {
        return Status::InvalidArgument(req.name + ": the lattice of template \"" +
                                       req.shapes[sh].clump->source.name +
                                       "\" would have more than 4e8 sites");
      }
      for (long a = 0; a < n[0]; ++a)
        for (long b = 0; b < n[1]; ++b)
          for (long c = 0; c < n[2]; ++c)
            sites[sh].emplace_back(start[0] + a * pitch, start[1] + b * pitch,
                                   start[2] + c * pitch);
      // Fisher-Yates with the block's own generator (std::shuffle's use of it is unspecified).
      for (size_t k = sites[sh].size(); k > 1; --k)
        std::swap(sites[sh][k - 1], sites[sh][static_cast<size_t>(Uniform(rng) * k)]);
    }
  }
  const char* axis = "xyz";
  std::vector<Eigen::Vector3d> sphere_centers;
  for (size_t n = 0; n < order.size(); ++n) {
    if (n % 256 == 0 && req.cancelled && req.cancelled())
      return Status::Cancelled(req.name + ": stopped on request after placing " +
                               std::to_string(n) + " of " + std::to_string(order.size()) +
                               " bodies");
    const PlacementShape& shape = req.shapes[order[n]];
    const PreparedClump& clump = *shape.clump;
    const double r = clump.bounding_radius;
    const Eigen::Vector3d lo = req.lo.array() + r + req.min_gap;
    const Eigen::Vector3d hi = req.hi.array() - r - req.min_gap;
    for (int i = 0; i < 3; ++i) {
      if (lo[i] > hi[i]) {
        return Status::InvalidArgument(req.name + ": region is too small along " + axis[i] +
                                       " for template \"" + clump.source.name +
                                       "\" (bounding diameter " + FormatNumber(2 * r) +
                                       " m, region " + FormatNumber(req.hi[i] - req.lo[i]) + " m)");
      }
    }
    bool placed = false;
    BodyInit body;
    const int sh = order[n];
    for (long attempt = 0; !placed && (req.lattice ? next_site[sh] < sites[sh].size()
                                                     : attempt < req.max_attempts);
         ++attempt) {
      Eigen::Vector3d x;
      if (req.lattice) {
        x = sites[sh][next_site[sh]++];
      } else {
        for (int i = 0; i < 3; ++i) x[i] = lo[i] + (hi[i] - lo[i]) * Uniform(rng);
      }
      if (req.inside && !req.inside(x, r + req.min_gap)) continue;
      x = req.origin + req.frame * x;
      const Eigen::Quaterniond q =
          req.random_orientation ? RandomRotation(rng) : Eigen::Quaterniond::Identity();
      if (!ClearOfBodies(x, r, req.min_gap)) continue;
      sphere_centers.clear();
      for (const Eigen::Vector3d& off : clump.body_offsets) sphere_centers.push_back(x + q * off);
      if (!ClearOfWalls(sphere_centers, clump.radii, r, x, req.min_gap)) continue;
      body.template_id = shape.template_id;
      body.material = shape.material;
      body.group = shape.group;
      body.position = x;
      body.orientation = q;
      body.velocity = req.velocity;
      if (req.velocity_spread > 0)
        for (int i = 0; i < 3; ++i) body.velocity[i] += req.velocity_spread * (2 * Uniform(rng) - 1);
      placed = true;
    }
    if (!placed && req.pass_over) {
      if (++report->passed_over >= PlacementRequest::kMaxPassedOver) break;
      continue;
    }
    if (!placed && req.lattice) {
      return Status::InvalidArgument(
          req.name + ": could not fit body " + std::to_string(n + 1) + " of " +
          std::to_string(order.size()) + ": every site of the lattice of template \"" +
          clump.source.name + "\" (" + std::to_string(sites[sh].size()) +
          ") is taken or blocked (placed " + std::to_string(n) +
          "); enlarge the region or insert fewer bodies");
    }
    if (!placed) {
      return Status::InvalidArgument(
          req.name + ": could not fit body " + std::to_string(n + 1) + " of " +
          std::to_string(order.size()) + " after " + std::to_string(req.max_attempts) +
          " attempts (placed " + std::to_string(n) +
          "); enlarge the region, insert fewer bodies or raise max_attempts");
    }
    const Cell c = CellOf(body.position);
    grid_[Key(c.i, c.j, c.k)].push_back(static_cast<int>(centers_.size()));
    centers_.push_back(body.position);
    radii_.push_back(r);
    out->push_back(body);
    ++report->bodies;
    report->mass += clump.props.mass;
  }
  return Status::Ok();
}

}  // namespace dem::scene
