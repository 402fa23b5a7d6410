// Engine::Step and its parts: integration, neighbour-list upkeep and the contact loops.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "worker/engine/engine.h"
#include "worker/engine/triangle_mesh.h"
#include "worker/engine/wall_search.h"

namespace dem {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Local non-viscous damping (Cundall; PFC's and Yade's NewtonIntegrator `damping`): each
// component of the load loses alpha times the magnitude of the body's net load on it (here
// with its weight `extra`), against the body's velocity on that axis. It removes energy where
// a body accelerates or oscillates and leaves steady motion (net load zero) alone. The load
// returned excludes `extra` again.
inline double DampedAxis(double f, double extra, double v, double alpha) {
  const double sign = v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0);
  return f - alpha * std::abs(f + extra) * sign;
}
inline Vec3 Damped(Vec3 f, Vec3 extra, Vec3 v, double alpha) {
  return {DampedAxis(f.x, extra.x, v.x, alpha), DampedAxis(f.y, extra.y, v.y, alpha),
          DampedAxis(f.z, extra.z, v.z, alpha)};
}

}  // namespace

void Engine::Step() {
  const double timed_before = times.total();
  const Clock::time_point t0 = Clock::now();
  KickDrift();
  times.integrate += Seconds(Clock::now() - t0);
  time += dt;
  ++step;
  UpdateWalls(time);
  // Sinks are checked every kSinkCheckEvery steps; a body in one forces the rebuild that
  // removes it (and a rebuild due anyway removes what has entered since the last check).
  const RebuildCause cause = NeedsRebuild();
  const bool sink_due = cause == RebuildCause::kNone && !sinks.empty() &&
                        step % kSinkCheckEvery == 0 && AnyBodyInSinks();
  if (sink_due || cause != RebuildCause::kNone) {
    switch (cause) {
      case RebuildCause::kPairs: ++times.builds_for_pairs; break;
      case RebuildCause::kPeriod: ++times.builds_for_period; break;
      case RebuildCause::kWalls: ++times.builds_for_walls; break;
      case RebuildCause::kNone: ++times.builds_for_sinks; break;
    }
    const Clock::time_point r0 = Clock::now();
    if (opt.sort_every > 0 && step - last_sort_step >= opt.sort_every) {
      SortSpheres(/*remove_sunk=*/!sinks.empty());
    } else if (!sinks.empty()) {
      RemoveSunkBodies();
    }
    Rebuild();
    times.rebuild += Seconds(Clock::now() - r0);
  }
  ComputeForces();  // adds its pair and wall parts
  // What the parts above did not time.
  times.other += Seconds(Clock::now() - t0) - (times.total() - timed_before);
  // The closing half kick of velocity Verlet is folded into the next step's opening one (one
  // pass over the spheres instead of two); Stats and snapshots add it when they report.
  half_kick_pending = true;
}

void Engine::UpdateWalls(double t) {
  for (size_t w = 0; w < walls.size(); ++w) {
    wall_offset[w] = walls[w].motion.OffsetAt(t);
    wall_velocity[w] = walls[w].motion.VelocityAt(t);
    wall_active[w] = t < walls[w].motion.remove_at ? 1 : 0;
  }
}

Engine::RebuildCause Engine::NeedsRebuild() const {
  // Sphere pairs: their displacements relative to each other, bounded globally or by blocks
  // (move_bounds.h; NaN bounds fail the comparisons). Walls: a body's largest displacement
  // and the walls' against its wall gap (the least of its spheres' at the build: their
  // distance to the nearest primitive missing from their rows, at least the skin). Where
  // bodies slide along a plate already listed, the gap, not the skin, bounds them: a few
  // clumps thrown clear at 3-5 m/s had rebuilt the whole 452k-sphere flume every 11 steps.
  // (The blocks do not know that opposite faces of a periodic box are neighbours.)
  const bool blocks_hold = !periodic.any() && moves.Largest() <= move_blocks.far_limit() &&
                           near_bound <= skin;
  if (!(moves.PairBound() <= skin) && !blocks_hold) return RebuildCause::kPairs;
  // A body that moves on alone (nothing near it moves against it) would never be put back
  // into a periodic box: a build a quarter period on does.
  if (periodic.any() && !(moves.Largest() <= 0.25 * periodic.shortest()))
    return RebuildCause::kPeriod;
  if (prims.empty()) return RebuildCause::kNone;
  double wall_move = 0.0;
  for (size_t w = 0; w < walls.size(); ++w)
    wall_move = std::max(wall_move, Norm(wall_offset[w] - wall_offset_at_build[w]));
  // (A periodic box keeps the one-skin rule: a rebuild is also what puts bodies back into
  // the box, and walls are not copied across its faces: a floor spanning the box must not
  // lose a body that has drifted past a face by more than a skin.)
  const double slack = periodic.any() ? skin - moves.Largest() : moves.wall_slack;
  return wall_move <= slack ? RebuildCause::kNone : RebuildCause::kWalls;
}

void Engine::Rebuild() {
  if (periodic.any()) WrapBodies();
  const int n = static_cast<int>(s.size());
  // The positions the lists are built from are the ones later moves are measured against.
  std::vector<Vec3>& x = x_at_build;
  std::vector<double>& r = build_r;
  x.resize(n);
  r.resize(n);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int i = 0; i < n; ++i) {
    x[i] = s.p[i].x;
    r[i] = s.p[i].r;
  }
  std::swap(spare_pairs, pairs);
  if (periodic.any()) {
    BuildPeriodicSphereList();
  } else {
    BuildSphereList(x, r, s.clump, skin, threads, with_rolling, spare_pairs, &pairs,
                    &list_scratch, simd);
  }
  std::swap(spare_wall_pairs, wall_pairs);
  BuildWallList(x, r, skin, prims, wall_offset, wall_active, threads, with_rolling,
                spare_wall_pairs, &wall_pairs, &wall_grid_cache, kWallGapSkins * skin,
                &wall_gap);
  AssignMoveBlocks();  // (after the wall list: it takes the gaps)

  wall_offset_at_build = wall_offset;
  ++builds;
  IndexWallRows();

  BalanceThreads();
}

void Engine::WrapBodies() {
  const long nc = static_cast<long>(c.size());
  for (long k = 0; k < nc; ++k) {
    const Vec3 sh = periodic.WrapShift(c.x[k]);
    if (sh.x == 0 && sh.y == 0 && sh.z == 0) continue;
    c.x[k] += sh;
    const int s0 = c.first_sphere[k], s1 = s0 + c.num_spheres[k];
    for (int i = s0; i < s1; ++i) s.p[i].x += sh;
  }
  for (size_t i = 0; i < s.size(); ++i)
    if (s.clump[i] < 0) s.p[i].x += periodic.WrapShift(s.p[i].x);
}

void Engine::BuildPeriodicSphereList() {
  const int n = static_cast<int>(s.size());
  double r_max = 0;
  for (double v : build_r) r_max = std::max(r_max, v);
  // A pair is listed within r_i + r_j + skin: a sphere further than that from every periodic
  // face has no partner through one.
  const double margin = 2 * r_max + skin;
  ghost_x.assign(x_at_build.begin(), x_at_build.end());
  ghost_r.assign(build_r.begin(), build_r.end());
  ghost_clump.assign(s.clump.begin(), s.clump.end());
  ghost_of.clear();
  for (int i = 0; i < n; ++i) {
    const Vec3 x = x_at_build[i];
    const double xa[3] = {x.x, x.y, x.z};
    double shift[3][2] = {{0, 0}, {0, 0}, {0, 0}};
    int options[3] = {1, 1, 1};
    for (int a = 0; a < 3; ++a) {
      if (!periodic.on[a]) continue;
      if (xa[a] < periodic.lo[a] + margin) {
        shift[a][options[a]++] = periodic.len[a];
      } else if (xa[a] > periodic.lo[a] + periodic.len[a] - margin) {
        shift[a][options[a]++] = -periodic.len[a];
      }
    }
    for (int ix = 0; ix < options[0]; ++ix)
      for (int iy = 0; iy < options[1]; ++iy)
        for (int iz = 0; iz < options[2]; ++iz) {
          if (ix == 0 && iy == 0 && iz == 0) continue;
          ghost_x.push_back(x + Vec3{shift[0][ix], shift[1][iy], shift[2][iz]});
          ghost_r.push_back(build_r[i]);
          ghost_clump.push_back(s.clump[i]);
          ghost_of.push_back(i);
        }
  }
  BuildSphereList(ghost_x, ghost_r, ghost_clump, skin, threads, with_rolling, no_pairs,
                  &ghost_pairs, &list_scratch, simd);
  // Fold: a pair of two real spheres stays; a pair of a real sphere p and a ghost of q is the
  // pair p-q through a face, found twice (p with q's ghost, q with p's): kept once, when
  // p < q, in p's row. Pairs of two ghosts are copies of pairs already found.
  std::vector<std::pair<int, int>> across;
  const int na = static_cast<int>(ghost_x.size());
  const int* start = ghost_pairs.start.data();
  const int* other = ghost_pairs.other.data();
  for (int a = 0; a < na; ++a) {
    for (int k = start[a]; k < start[a + 1]; ++k) {
      const int b = other[k];
      if ((a < n) == (b < n)) continue;
      const int real = a < n ? a : b;
      const int orig = ghost_of[(a < n ? b : a) - n];
      if (real < orig) across.emplace_back(real, orig);
    }
  }
  std::sort(across.begin(), across.end());
  pairs.start.assign(n + 1, 0);
  pairs.other.clear();
  size_t e = 0;
  for (int i = 0; i < n; ++i) {
    pairs.start[i] = static_cast<int>(pairs.other.size());
    // The row's real partners come first (ascending; ghosts are numbered after every sphere).
    int k = start[i];
    const int k1 = start[i + 1];
    while (k < k1 || (e < across.size() && across[e].first == i)) {
      const bool take_row = k < k1 && other[k] < n &&
                            (e >= across.size() || across[e].first != i ||
                             other[k] < across[e].second);
      if (take_row) {
        pairs.other.push_back(other[k++]);
      } else if (e < across.size() && across[e].first == i) {
        pairs.other.push_back(across[e++].second);
      } else {
        k = k1;  // the rest of the row are ghosts
      }
    }
  }
  pairs.start[n] = static_cast<int>(pairs.other.size());
  InitHistory(with_rolling, threads, spare_pairs, &pairs, /*symmetric=*/true);
}

void Engine::AssignMoveBlocks() {
  // Units: the clumps (by their first sphere), then the free spheres.
  const size_t nc = c.size();
  std::vector<Vec3>& ref = move_ref;
  std::vector<double>& gap = move_gap;
  ref.resize(nc);
  gap.resize(nc);
  // Wall gaps from a build of these spheres; none yet (spheres added since: a rebuild is due
  // anyway) gives no slack.
  const bool have_gap = wall_gap.size() == s.size();
  auto gap_of = [&](int i) { return have_gap ? wall_gap[i] : 0.0; };
  double reach = 0.0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : reach)
  for (long k = 0; k < static_cast<long>(nc); ++k) {
    const int s0 = c.first_sphere[k], s1 = s0 + c.num_spheres[k];
    ref[k] = x_at_build[s0];
    gap[k] = gap_of(s0);
    for (int i = s0; i < s1; ++i) {
      reach = std::max(reach, Norm(x_at_build[i] - ref[k]) + s.p[i].r);
      gap[k] = std::min(gap[k], gap_of(i));
    }
  }
  free_unit.resize(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.clump[i] >= 0) continue;
    free_unit[i] = static_cast<int>(ref.size());
    ref.push_back(x_at_build[i]);
    gap.push_back(gap_of(static_cast<int>(i)));
    reach = std::max(reach, s.p[i].r);
  }
  // (A reference at infinity, "rebuild now", makes the reach infinite and the blocks hold
  // nothing: the global bound, then infinite too, rebuilds.)
  if (!std::isfinite(reach)) reach = 0.0;
  // Blocks of 2 reach + 8 skin: bodies of blocks that are not neighbours cannot touch before
  // some sphere has moved 4 skins, eight times what the classic rule allows.
  move_blocks.Assign(ref, gap, 2.0 * reach + 8.0 * skin, reach, threads, s.size(), c.size());
}

void Engine::IndexWallRows() {
  wall_rows.clear();
  const int n = static_cast<int>(wall_pairs.start.size()) - 1;
  for (int i = 0; i < n; ++i)
    if (wall_pairs.start[i + 1] > wall_pairs.start[i]) wall_rows.push_back(i);
}

void Engine::BalanceThreads() {
  // Contiguous owner ranges of equal estimated cost: a list pair costs one unit, a pair in
  // contact (as the carried-over histories say) kContactCost more. Balancing list pairs alone
  // left the thread with the dense bottom of a pile with most of the contacts.
  constexpr long kContactCost = 6;
  const int n = static_cast<int>(s.size());
  thread_begin.assign(threads + 1, n);
  thread_begin[0] = 0;
  if (threads > 1) {
    // The running cost in parallel: each thread sums its share of the owners, then adds the
    // shares before it (serial, the pass over 452k owners and 1.45M pairs was 8-10 ms of a
    // full-scale build). Integer sums: the same ranges however the work is split.
    std::vector<long>& cum = balance_cum;
    cum.resize(static_cast<size_t>(n) + 1);
    cum[0] = 0;
    std::vector<long> share(threads + 1, 0);
    const int* start = pairs.start.data();
    const uint8_t* active = pairs.active.data();
#pragma omp parallel num_threads(threads)
    {
      const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
      const int i0 = static_cast<int>(static_cast<long>(n) * tid / nt);
      const int i1 = static_cast<int>(static_cast<long>(n) * (tid + 1) / nt);
      long sum = 0;
      for (int i = i0; i < i1; ++i) {
        long c = start[i + 1] - start[i];
        for (int k = start[i]; k < start[i + 1]; ++k) c += kContactCost * active[k];
        sum += c;
        cum[i + 1] = sum;
      }
      share[tid + 1] = sum;
#pragma omp barrier
      long before = 0;
      for (int t = 0; t <= tid; ++t) before += share[t];
      if (before != 0)
        for (int i = i0; i < i1; ++i) cum[i + 1] += before;
    }
    // The first owner whose running cost reaches each thread's share (cum ascends).
    int i = 0;
    for (int t = 1; t < threads; ++t) {
      const long target = cum[n] * t / threads;
      i = static_cast<int>(std::lower_bound(cum.begin() + i, cum.begin() + n, target) - cum.begin());
      thread_begin[t] = i;
    }
  }
  if (threads > 1 && buf[0].size() != static_cast<size_t>(n)) ResetPairBuffers(n);
}

void Engine::ResetPairBuffers(int n) {
  for (int t = 0; t < threads && threads > 1; ++t) {
    buf[t].assign(n, SphereLoad{});
    buf_flag[t].assign(n, 0);
    buf_touched[t].clear();
  }
}

void Engine::ZeroLoads() {
  std::fill(s.load.begin(), s.load.end(), SphereLoad{});
}

void Engine::ComputeForces() {
  const bool want_stats = stats_requested;
  if (want_stats)
    for (auto& v : stats_acc) std::fill(v.begin(), v.end(), ContactAcc{});
  records_valid = want_stats && records_requested;
  records.assign(records_valid ? threads : 0, {});
  const Clock::time_point t0 = Clock::now();
  PairForces();
  const Clock::time_point t1 = Clock::now();
  WallForces();
  const Clock::time_point t2 = Clock::now();
  times.pair_forces += Seconds(t1 - t0);
  times.wall_forces += Seconds(t2 - t1);
  if (want_stats) {
    last_stats.assign(NumTypes(), ContactAcc{});
    for (const auto& v : stats_acc)
      for (int t = 0; t < NumTypes(); ++t) last_stats[t].Merge(v[t]);
  }
  stats_valid = want_stats;
  stats_requested = false;
  records_requested = false;
  // Clumps collect the forces and torques of their spheres, and clear them for the next step
  // while the lines are in cache (KickDrift clears only free spheres' loads, so no pass over
  // every sphere's load remains).
  const long nc = static_cast<long>(c.size());
  const double alpha = local_damping;
  const Vec3 grav{opt.gravity.x(), opt.gravity.y(), opt.gravity.z()};
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long k = 0; k < nc; ++k) {
    Vec3 f{}, t{};
    const int s0 = c.first_sphere[k], s1 = s0 + c.num_spheres[k];
    for (int i = s0; i < s1; ++i) {
      f += s.load[i].f;
      t += s.load[i].t + Cross(s.offset[i], s.load[i].f);
      s.load[i] = SphereLoad{};
    }
    if (alpha > 0) {
      f = Damped(f, c.mass[k] * grav, c.v[k], alpha);
      t = Damped(t, Vec3{}, c.w[k], alpha);
    }
    c.f[k] = f;
    c.t[k] = t;
  }
  if (alpha > 0) {
    const long n = static_cast<long>(s.size());
#pragma omp parallel for num_threads(threads) schedule(static)
    for (long i = 0; i < n; ++i) {
      if (s.clump[i] >= 0) continue;
      s.load[i].f = Damped(s.load[i].f, s.mass[i] * grav, s.k[i].v, alpha);
      s.load[i].t = Damped(s.load[i].t, Vec3{}, s.k[i].w, alpha);
    }
  }
}

void Engine::WallForces() {
  const bool loads = track_wall_loads;
  if (loads) {
    std::fill(wall_loads.begin(), wall_loads.end(), WallLoad{});
    if (wall_pair_load.size() < wall_pairs.size()) wall_pair_load.resize(wall_pairs.size());
  }
  if (wall_pairs.size() == 0) return;
  const bool want_stats = stats_requested;
  const bool tensile = opt.allow_tensile_normal;
  const long nr = static_cast<long>(wall_rows.size());
  const double h = dt;
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
    std::vector<ContactAcc>& acc = stats_acc[tid];
    std::vector<MeshContactCandidate> cand;
    // Over the spheres that have wall pairs (a few percent of them), their records asked for
    // a few rows ahead: in a system bigger than the cache, the pair loop has evicted them and
    // the scattered rows defeat the hardware prefetcher (100k spheres: a third dearer per
    // sphere than 20k without this).
    constexpr long kAhead = 4;
    const int* rows = wall_rows.data();
#pragma omp for schedule(static)
    for (long q = 0; q < nr; ++q) {
      if (q + kAhead < nr) {
        const int a = rows[q + kAhead];
        __builtin_prefetch(&s.p[a]);
        __builtin_prefetch(&s.k[a]);
        __builtin_prefetch(&s.load[a], 1);
        __builtin_prefetch(reinterpret_cast<const char*>(&s.load[a] + 1) - 1, 1);
        __builtin_prefetch(&s.mass[a]);
        __builtin_prefetch(&wall_pairs.hist[wall_pairs.start[a]], 1);
      }
      const int i = rows[q];
      const int k0 = wall_pairs.start[i], k1 = wall_pairs.start[i + 1];
      const Vec3 xi = s.p[i].x;
      const double ri = s.p[i].r;
      ContactGeometry g;
      g.r_i = ri;
      g.r_j = 0;
      g.r_eff = ri;
      g.m_eff = s.mass[i];
      g.v_i = s.k[i].v;
      g.w_i = s.k[i].w;
      g.w_j = {};
      g.wall = true;
      // Mesh triangles of one wall are resolved together so that shared edges and vertices
      // give one contact (see ResolveMeshContacts).
      cand.clear();
      for (int k = k0; k < k1; ++k) {
        const WallPrimitive& pr = prims[wall_pairs.other[k]];
        if (pr.kind != PrimitiveKind::kTriangle || !wall_active[pr.wall]) continue;
        MeshContactCandidate mc;
        mc.primitive = wall_pairs.other[k];
        mc.point = ClosestPointOnTriangle(xi, pr.a + wall_offset[pr.wall],
                                          pr.b + wall_offset[pr.wall],
                                          pr.c + wall_offset[pr.wall], &mc.feature);
        mc.distance = Norm(xi - mc.point);
        mc.keep = mc.distance < ri;
        if (mc.keep) cand.push_back(mc);
      }
      if (cand.size() > 1) ResolveMeshContacts(prims, cand);
      size_t ci = 0;
      for (int k = k0; k < k1; ++k) {
        const int p = wall_pairs.other[k];
        const WallPrimitive& pr = prims[p];
        bool touching = false;
        if (wall_active[pr.wall]) {
          const Vec3 off = wall_offset[pr.wall];
          if (pr.kind == PrimitiveKind::kPlane) {
            const double sd = Dot(xi - (pr.a + off), pr.n);
            if (sd < ri) {
              touching = true;
              g.n = pr.n;
              g.overlap = ri - sd;
            }
          } else if (pr.kind == PrimitiveKind::kRectangle) {
            const Vec3 cp = ClosestPointOnRectangle(xi, pr.a + off, pr.b, pr.c);
            const Vec3 d = xi - cp;
            const double d2 = Norm2(d);
            if (d2 < ri * ri && d2 > 0.0) {
              touching = true;
              const double dist = std::sqrt(d2);
              g.n = (1.0 / dist) * d;
              g.overlap = ri - dist;
            }
          } else {
            while (ci < cand.size() && cand[ci].primitive < p) ++ci;
            if (ci < cand.size() && cand[ci].primitive == p && cand[ci].keep &&
                cand[ci].distance > 0.0) {
              touching = true;
              g.n = (1.0 / cand[ci].distance) * (xi - cand[ci].point);
              g.overlap = ri - cand[ci].distance;
            }
          }
        }
        if (!touching) {
          if (wall_pairs.active[k]) {
            wall_pairs.active[k] = 0;
            wall_pairs.hist[k] = ContactHistory{};
            if (with_rolling) wall_pairs.rolling[k] = Vec3{};
          }
          continue;
        }
        wall_pairs.active[k] = 1;
        g.v_j = wall_velocity[pr.wall];
        ContactForce cf;
        HertzMindlin(pair_table[s.k[i].mat * num_mat + walls[pr.wall].material], g, h, tensile,
                     wall_pairs.hist[k], with_rolling ? &wall_pairs.rolling[k] : nullptr, cf);
        s.load[i].f += cf.force;
        s.load[i].t += cf.torque_i;
        if (want_stats) acc[WallType(s.k[i].group)].Add(cf, g.n, g.overlap);
        if (loads) {
          // The wall takes -F and the opposite of the sphere's couple about its centre, so
          // its moment about P is -((x_i - P) x F + torque_i): no contact point needed.
          const Vec3 arm = xi - (wall_load_point[pr.wall] + wall_offset[pr.wall]);
          wall_pair_load[k] = {-cf.force, -(Cross(arm, cf.force) + cf.torque_i)};
        }
      }
    }
  }
  if (loads) {
    const long np = static_cast<long>(wall_pairs.size());
    for (long k = 0; k < np; ++k) {
      if (!wall_pairs.active[k]) continue;
      WallLoad& w = wall_loads[prims[wall_pairs.other[k]].wall];
      w.force += wall_pair_load[k].force;
      w.torque += wall_pair_load[k].torque;
    }
  }
}

void Engine::KickDrift() {
  // Kick by half a step after Initialize (velocities synchronous), else by a whole one (the
  // previous step's closing half plus this one's opening half). Loads are cleared once used
  // (clump members' already, by ComputeForces).
  const double h = half_kick_pending ? dt : 0.5 * dt;
  const Vec3 grav{opt.gravity.x(), opt.gravity.y(), opt.gravity.z()};
  const long n = static_cast<long>(s.size());
  if (!move_blocks.assigned(s.size(), c.size())) AssignMoveBlocks();
  move_blocks.Begin(threads);
  const long nc = static_cast<long>(c.size());
  const ClumpStep step_const{h, dt, 0.5 * dt, grav};
  int lanes = 1;
  const MoveClumpLanesFn move_lanes = ClumpLanes(simd, &lanes);
  const long groups = (nc + lanes - 1) / lanes;
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
    {
      // Free spheres, into an adder of their own: its run stays in registers (the clump
      // loop's has its address taken), and each sphere is its own body.
      MoveBlocks::Adder free_blocks(&move_blocks, tid);
#pragma omp for schedule(static) nowait
      for (long i = 0; i < n; ++i) {
        if (s.clump[i] < 0) {
          s.k[i].v += h * (s.inv_mass[i] * s.load[i].f + grav);
          s.k[i].w += (h * s.inv_inertia[i]) * s.load[i].t;
          s.p[i].x += dt * s.k[i].v;
          free_blocks.AddSphere(free_unit[i], s.p[i].x - x_at_build[i]);
          s.load[i] = SphereLoad{};
        }
      }
    }
    MoveBlocks::Adder blocks(&move_blocks, tid);
    // Clumps: kick, drift, rotate, then place their members (one pass), `lanes` at a time
    // (the same bits as one at a time; clump_motion.cc).
    Eigen::Matrix3d rot[8];
#pragma omp for schedule(static)
    for (long g = 0; g < groups; ++g) {
      const long k0 = g * lanes, k1 = std::min(nc, k0 + lanes);
      if (k1 - k0 == lanes && move_lanes(c, k0, step_const, rot)) {
        for (long k = k0; k < k1; ++k) PlaceMembers(k, rot[k - k0], &blocks);
      } else {
        for (long k = k0; k < k1; ++k) {
          MoveClump(c, k, step_const, &rot[0]);
          PlaceMembers(k, rot[0], &blocks);
        }
      }
    }
  }
  near_bound = move_blocks.NearBound(threads);
  moves = move_blocks.global();
}

void Engine::PlaceMembers(long k, const Eigen::Matrix3d& rot, MoveBlocks::Adder* blocks) {
  double max2 = 0.0;
  MoveBox box;
  const int s0 = c.first_sphere[k], s1 = s0 + c.num_spheres[k];
  for (int i = s0; i < s1; ++i) {
    const Vec3 off = Rotate(rot, s.body_offset[i]);
    s.offset[i] = off;
    s.p[i].x = c.x[k] + off;
    s.k[i].v = c.v[k] + Cross(c.w[k], off);
    s.k[i].w = c.w[k];
    const Vec3 d = s.p[i].x - x_at_build[i];
    box.Add(d);
    max2 = std::max(max2, Norm2(d));
  }
  if (blocks != nullptr) blocks->Add(static_cast<int>(k), box, max2);
}

void Engine::UpdateClumpMembers() {
  const long nc = static_cast<long>(c.size());
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long k = 0; k < nc; ++k) PlaceMembers(k, c.q[k].toRotationMatrix(), nullptr);
}

}  // namespace dem
