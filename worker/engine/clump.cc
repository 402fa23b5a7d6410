#include "worker/engine/clump.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

namespace dem {
namespace {

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n; Numerical Recipes' gauleg).
void GaussLegendre(int n, std::vector<double>* x, std::vector<double>* w) {
  x->assign(n, 0.0);
  w->assign(n, 0.0);
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    double pp = 0;
    for (int it = 0; it < 100; ++it) {
      double p1 = 1.0, p2 = 0.0;
      for (int j = 0; j < n; ++j) {
        const double p3 = p2;
        p2 = p1;
        p1 = ((2.0 * j + 1.0) * z * p2 - j * p3) / (j + 1);
      }
      pp = n * (z * p1 - p2) / (z * z - 1.0);
      const double dz = p1 / pp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    (*x)[i] = -z;
    (*x)[n - 1 - i] = z;
    (*w)[i] = (*w)[n - 1 - i] = 2.0 / ((1.0 - z * z) * pp * pp);
  }
}

struct Moments {
  double v = 0;                                   // integral of 1
  Eigen::Vector3d m1 = Eigen::Vector3d::Zero();   // integral of x
  Eigen::Matrix3d m2 = Eigen::Matrix3d::Zero();   // integral of x x^T
};

// Integrates over the union as the disjoint pieces S_i \ (S_0 u ... u S_{i-1}).
Moments Integrate(const ClumpTemplate& t, int n_theta) {
  std::vector<double> ct, wt;
  GaussLegendre(n_theta, &ct, &wt);
  const int n_phi = 2 * n_theta;
  const double w_phi = 2.0 * M_PI / n_phi;
  // The azimuths' cosines and sines, once (the same values std::cos/std::sin give in the loop).
  std::vector<double> cos_phi(n_phi), sin_phi(n_phi);
  for (int b = 0; b < n_phi; ++b) {
    const double phi = (b + 0.5) * w_phi;
    cos_phi[b] = std::cos(phi);
    sin_phi[b] = std::sin(phi);
  }
  Moments out;
  std::vector<std::pair<double, double>> segs, next;
  for (size_t i = 0; i < t.spheres.size(); ++i) {
    const Eigen::Vector3d c = t.spheres[i].center;
    const double r_i = t.spheres[i].radius;
    double v = 0, a3 = 0, a4 = 0;  // per sphere: sums of w * int r^2, r^3, r^4
    Eigen::Vector3d s3 = Eigen::Vector3d::Zero();
    Eigen::Matrix3d s4 = Eigen::Matrix3d::Zero();
    for (int a = 0; a < n_theta; ++a) {
      const double cz = ct[a], sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
      for (int b = 0; b < n_phi; ++b) {
        const Eigen::Vector3d u(sz * cos_phi[b], sz * sin_phi[b], cz);
        segs.assign(1, {0.0, r_i});
        for (size_t j = 0; j < i && !segs.empty(); ++j) {
          const Eigen::Vector3d d = c - t.spheres[j].center;
          const double bb = u.dot(d);
          const double cc = d.squaredNorm() - t.spheres[j].radius * t.spheres[j].radius;
          const double disc = bb * bb - cc;
          if (disc <= 0) continue;
          const double lo = -bb - std::sqrt(disc), hi = -bb + std::sqrt(disc);
          next.clear();
          for (auto [s0, s1] : segs) {
            if (hi <= s0 || lo >= s1) {
              next.push_back({s0, s1});
              continue;
            }
            if (lo > s0) next.push_back({s0, lo});
            if (hi < s1) next.push_back({hi, s1});
          }
          segs.swap(next);
        }
        const double w = wt[a] * w_phi;
        double i2 = 0, i3 = 0, i4 = 0;
        for (auto [s0, s1] : segs) {
          i2 += (s1 * s1 * s1 - s0 * s0 * s0) / 3.0;
          i3 += (std::pow(s1, 4) - std::pow(s0, 4)) / 4.0;
          i4 += (std::pow(s1, 5) - std::pow(s0, 5)) / 5.0;
        }
        v += w * i2;
        s3 += (w * i3) * u;
        s4 += (w * i4) * (u * u.transpose());
        (void)a3;
        (void)a4;
      }
    }
    // x = c + r u:  int x = c V + int r^3 u ;  int x x^T = c c^T V + c s3^T + s3 c^T + s4.
    out.v += v;
    out.m1 += c * v + s3;
    out.m2 += c * c.transpose() * v + c * s3.transpose() + s3 * c.transpose() + s4;
  }
  return out;
}

double RelChange(const Moments& a, const Moments& b, double scale_len) {
  const double dv = std::abs(a.v - b.v) / b.v;
  const double dm1 = (a.m1 - b.m1).norm() / (b.v * scale_len);
  const double dm2 = (a.m2 - b.m2).norm() / std::max(b.m2.norm(), 1e-300);
  return std::max({dv, dm1, dm2});
}

}  // namespace

Status ClumpTemplate::Validate() const {
  if (spheres.empty()) return Status::InvalidArgument("spheres: at least one sphere is required");
  for (size_t i = 0; i < spheres.size(); ++i) {
    const double r = spheres[i].radius;
    if (!(r > 0) || !std::isfinite(r))
      return Status::InvalidArgument("spheres[" + std::to_string(i) +
                                     "].radius must be > 0 m, got " + std::to_string(r));
    if (!spheres[i].center.allFinite())
      return Status::InvalidArgument("spheres[" + std::to_string(i) + "].center must be finite");
  }
  return Status::Ok();
}

namespace {

Result<MassProperties> IntegrateMassProperties(const ClumpTemplate& t, double density,
                                               double tolerance);

// The properties computed so far in this process, by the exact bits of what they depend on
// (the spheres, the density, the tolerance; not the name): a worker serving many cases of one
// preset integrates each template once instead of once a case (2.7 s of a quick case's start).
class MassPropertiesCache {
 public:
  static std::string Key(const ClumpTemplate& t, double density, double tolerance) {
    std::string key;
    auto put = [&key](double v) { key.append(reinterpret_cast<const char*>(&v), sizeof v); };
    put(density);
    put(tolerance);
    for (const SphereSpec& s : t.spheres) {
      put(s.center.x());
      put(s.center.y());
      put(s.center.z());
      put(s.radius);
    }
    return key;
  }
  std::optional<MassProperties> Find(const std::string& key) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = map_.find(key);
    if (it == map_.end()) return std::nullopt;
    return it->second;
  }
  void Put(const std::string& key, const MassProperties& p) {
    std::lock_guard<std::mutex> lock(mu_);
    if (map_.size() >= kMaxEntries) map_.clear();
    map_.emplace(key, p);
  }

 private:
  static constexpr size_t kMaxEntries = 256;
  std::mutex mu_;
  std::map<std::string, MassProperties> map_;
};

MassPropertiesCache& Cache() {
  static MassPropertiesCache* cache = new MassPropertiesCache;
  return *cache;
}

}  // namespace

Result<MassProperties> ComputeMassProperties(const ClumpTemplate& t, double density,
                                             double tolerance) {
  DEM_RETURN_IF_ERROR(t.Validate().WithPrefix("template " + t.name));
  if (!(density > 0)) return Status::InvalidArgument("density must be > 0 kg/m^3");
  const std::string key = MassPropertiesCache::Key(t, density, tolerance);
  if (std::optional<MassProperties> known = Cache().Find(key)) return *known;
  Result<MassProperties> p = IntegrateMassProperties(t, density, tolerance);
  if (p.ok()) Cache().Put(key, *p);
  return p;
}

namespace {

Result<MassProperties> IntegrateMassProperties(const ClumpTemplate& t, double density,
                                               double tolerance) {
  double rmax = 0;
  for (const auto& s : t.spheres) rmax = std::max(rmax, s.radius);
  Moments m;
  double change = 0;
  if (t.spheres.size() == 1) {
    m = Integrate(t, 4);  // constant integrand: exact at any resolution
  } else {
    int n = 16;
    Moments prev = Integrate(t, n);
    for (;;) {
      n *= 2;
      m = Integrate(t, n);
      change = RelChange(prev, m, rmax);
      if (change <= tolerance || n >= 1024) break;
      prev = m;
    }
  }
  MassProperties p;
  p.volume = m.v;
  p.mass = density * m.v;
  p.center = m.m1 / m.v;
  const Eigen::Matrix3d s = density * (m.m2 - m.v * p.center * p.center.transpose());
  p.inertia = s.trace() * Eigen::Matrix3d::Identity() - s;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p.inertia);
  p.principal = eig.eigenvalues();
  p.axes = eig.eigenvectors();
  if (p.axes.determinant() < 0) p.axes.col(2) *= -1.0;  // keep a right-handed frame
  p.relative_error = change;
  return p;
}

}  // namespace

Result<PreparedClump> PrepareClump(const ClumpTemplate& t, double density, double tolerance) {
  auto props = ComputeMassProperties(t, density, tolerance);
  if (!props.ok()) return props.status();
  PreparedClump c;
  c.source = t;
  c.props = *props;
  c.min_radius = 1e300;
  for (const auto& s : t.spheres) {
    const Eigen::Vector3d off = c.props.axes.transpose() * (s.center - c.props.center);
    c.body_offsets.push_back(off);
    c.radii.push_back(s.radius);
    c.bounding_radius = std::max(c.bounding_radius, off.norm() + s.radius);
    c.min_radius = std::min(c.min_radius, s.radius);
  }
  return c;
}

PreparedClump ScalePreparedClump(const PreparedClump& base, double scale) {
  PreparedClump p = base;
  const double s3 = scale * scale * scale, s5 = s3 * scale * scale;
  for (SphereSpec& sp : p.source.spheres) {
    sp.center *= scale;
    sp.radius *= scale;
  }
  p.props.volume *= s3;
  p.props.mass *= s3;
  p.props.center *= scale;
  p.props.inertia *= s5;
  p.props.principal *= s5;
  for (Eigen::Vector3d& o : p.body_offsets) o *= scale;
  for (double& r : p.radii) r *= scale;
  p.bounding_radius *= scale;
  p.min_radius *= scale;
  p.scale = base.scale * scale;
  return p;
}

double EquivalentDiameter(const PreparedClump& pc) {
  return std::cbrt(6.0 * pc.props.volume / 3.14159265358979323846);
}

}  // namespace dem
