// Engine checkpoints: a binary dump of the complete dynamic state. Restoring it into an engine
// built by the same set-up calls continues the run bit for bit: forces of the last step, the
// neighbour lists (their order fixes the summation order) and every contact history are saved.
#include <array>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <climits>
#include <limits>
#include <cstdint>
#include <type_traits>
#include <cstdio>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

#include "worker/engine/byte_io.h"
#include "worker/engine/engine.h"

namespace dem {
namespace {

// Version 5 added the body count to the header and, at the end, the bodies' ids and what the
// sinks removed (a checkpoint may hold fewer bodies than the set-up made); version 6 the
// spheres' wall gaps of the last build (Engine::wall_gap: they decide when the lists are
// rebuilt). Version 4 files (no sinks, ids equal to indices) and version 5 files (their lists
// built to the rule that every sphere's gap was the skin) are still read.
constexpr char kMagic[8] = {'D', 'E', 'M', 'C', 'K', 'P', 'T', '6'};
constexpr char kMagicV5[8] = {'D', 'E', 'M', 'C', 'K', 'P', 'T', '5'};
constexpr char kMagicV4[8] = {'D', 'E', 'M', 'C', 'K', 'P', 'T', '4'};

// Quaternions as plain 4-doubles (Eigen's type is not trivially copyable in every build).
std::vector<std::array<double, 4>> PackQ(const std::vector<Eigen::Quaterniond>& q) {
  std::vector<std::array<double, 4>> out(q.size());
  for (size_t k = 0; k < q.size(); ++k) out[k] = {q[k].w(), q[k].x(), q[k].y(), q[k].z()};
  return out;
}

void PutList(ByteWriter& w, const NeighborList& l) {
  w.PutVec(l.start);
  w.PutVec(l.other);
  w.PutVec(l.hist);
  w.PutVec(l.active);
  w.PutVec(l.rolling);
}

// Reads a list of `owners` rows whose partners are below `partners`; false if it is not one
// (the loops index with it unchecked).
bool GetList(ByteReader& r, NeighborList& l, long owners, long partners) {
  r.GetVec(l.start, owners + 1);
  r.GetVec(l.other);
  r.GetVec(l.hist, static_cast<long>(l.other.size()));
  r.GetVec(l.active, static_cast<long>(l.other.size()));
  r.GetVec(l.rolling);
  if (!r.ok() || l.start.empty() || l.start[0] != 0 ||
      static_cast<size_t>(l.start.back()) != l.other.size() ||
      (!l.rolling.empty() && l.rolling.size() != l.other.size()))
    return false;
  for (size_t i = 1; i < l.start.size(); ++i)
    if (l.start[i] < l.start[i - 1]) return false;
  for (int j : l.other)
    if (j < 0 || j >= partners) return false;
  return true;
}

// Bodies as three int32s each (clump flag, index, template): BodyRef's own bytes hold padding
// and a bool, which a corrupt file could fill with a value no bool has. Version 4 files hold
// the raw struct, decoded field by field.
std::vector<std::array<int32_t, 3>> PackBodies(const std::vector<BodyRef>& v) {
  std::vector<std::array<int32_t, 3>> out(v.size());
  for (size_t b = 0; b < v.size(); ++b) out[b] = {v[b].clump ? 1 : 0, v[b].index, v[b].template_id};
  return out;
}
void UnpackBodies(const std::vector<std::array<int32_t, 3>>& in, std::vector<BodyRef>* v) {
  v->resize(in.size());
  for (size_t b = 0; b < in.size(); ++b) {
    (*v)[b].clump = in[b][0] != 0;
    (*v)[b].index = in[b][1];
    (*v)[b].template_id = in[b][2];
  }
}
using RawBodyRef = std::array<unsigned char, sizeof(BodyRef)>;
void UnpackRawBodies(const std::vector<RawBodyRef>& in, std::vector<BodyRef>* v) {
  v->resize(in.size());
  for (size_t b = 0; b < in.size(); ++b) {
    (*v)[b].clump = in[b][offsetof(BodyRef, clump)] != 0;
    std::memcpy(&(*v)[b].index, in[b].data() + offsetof(BodyRef, index), sizeof(int));
    std::memcpy(&(*v)[b].template_id, in[b].data() + offsetof(BodyRef, template_id), sizeof(int));
  }
}

// The loops index the sphere, clump and body arrays with each other, and the tables with a
// sphere's material, group and species, unchecked: a file that does not tie them together is
// refused. Each body names its spheres (a free sphere, or a clump's run of them), each sphere
// and clump belongs to exactly one body, and their back references agree.
// Every double of every element finite: a checkpoint of NaN positions loaded and ran on
// (tests/fuzz; its 6e23 m positions made the next rebuild's cell index overflow an int, now
// clamped in the grids). No bound on the size: a state this build saved must load.
template <class T>
bool AllFinite(const std::vector<T>& v, double bound = std::numeric_limits<double>::max()) {
  static_assert(sizeof(T) % sizeof(double) == 0 && std::is_trivially_copyable_v<T>);
  for (const T& e : v) {
    double d[sizeof(T) / sizeof(double)];
    std::memcpy(d, &e, sizeof(T));
    for (double x : d)
      if (!(std::abs(x) <= bound)) return false;  // NaN fails too
  }
  return true;
}

bool KinematicsFinite(const std::vector<SphereKin>& k) {
  for (const SphereKin& e : k)
    if (!(std::isfinite(e.v.x) && std::isfinite(e.v.y) && std::isfinite(e.v.z) &&
          std::isfinite(e.w.x) && std::isfinite(e.w.y) && std::isfinite(e.w.z)))
      return false;
  return true;
}

bool ConsistentBodies(const Engine& e, int64_t next_id) {
  const long n = static_cast<long>(e.s.size()), m = static_cast<long>(e.c.size());
  const long nb = static_cast<long>(e.bodies.size());
  if (next_id < nb || next_id > INT32_MAX || static_cast<long>(e.body_id.size()) != nb)
    return false;
  std::vector<uint8_t> sphere_seen(n, 0), clump_seen(m, 0);
  for (long b = 0; b < nb; ++b) {
    const BodyRef& ref = e.bodies[b];
    if (ref.template_id < 0 || ref.template_id >= static_cast<int>(e.templates.size()))
      return false;
    if (!ref.clump) {
      const long i = ref.index;
      if (i < 0 || i >= n || sphere_seen[i] || e.s.clump[i] != -1 || e.s.body[i] != b)
        return false;
      sphere_seen[i] = 1;
      continue;
    }
    const long k = ref.index;
    if (k < 0 || k >= m || clump_seen[k] || e.c.body[k] != b) return false;
    clump_seen[k] = 1;
    const long s0 = e.c.first_sphere[k], ns = e.c.num_spheres[k];
    if (s0 < 0 || ns < 1 || ns > n || s0 > n - ns) return false;
    for (long i = s0; i < s0 + ns; ++i) {
      if (sphere_seen[i] || e.s.clump[i] != k || e.s.body[i] != b) return false;
      sphere_seen[i] = 1;
    }
  }
  for (long i = 0; i < n; ++i) {
    const SphereKin& kin = e.s.k[i];
    if (!sphere_seen[i] || kin.mat < 0 || kin.mat >= e.num_mat || kin.group < 0 ||
        kin.group >= static_cast<int>(e.group_index.size()) || e.group_index[kin.group] < 0 ||
        kin.species < -1 || kin.species >= e.num_species)
      return false;
  }
  for (long k = 0; k < m; ++k)
    if (!clump_seen[k]) return false;
  for (long b = 0; b < nb; ++b)
    if (e.body_id[b] < 0 || e.body_id[b] >= next_id) return false;
  for (const SinkCount& sc : e.removed)
    if (sc.sink < 0 || sc.sink >= static_cast<int>(e.sinks.size()) || sc.bodies < 0) return false;
  return true;
}

}  // namespace

Status Engine::SaveCheckpoint(const std::string& path) const {
  if (!initialized) return Status::FailedPrecondition("checkpoint: Initialize() first");
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Status::IoError("cannot open " + tmp + ": " + std::strerror(errno));
  ByteWriter w(f);
  for (char ch : kMagic) w.Put(ch);
  w.Put<uint64_t>(s.size());
  w.Put<uint64_t>(c.size());
  w.Put<uint64_t>(walls.size());
  w.Put<uint64_t>(prims.size());
  w.Put<uint64_t>(bodies.size());
  w.Put<int64_t>(next_body_id);  // bodies ever added: the set-up's count
  w.Put(skin);                   // of the lists saved below
  w.Put(time);
  w.Put(step);
  w.Put(dt);
  w.Put(builds);
  w.Put<int32_t>(threads);
  w.Put<uint8_t>(half_kick_pending ? 1 : 0);
  w.PutVec(s.p);
  w.PutVec(s.k);
  w.PutVec(s.load);
  w.PutVec(s.offset);
  // The sphere order (SortSpheres permutes it) and what depends on it.
  w.PutVec(s.mass);
  w.PutVec(s.inv_mass);
  w.PutVec(s.inv_inertia);
  w.PutVec(s.clump);
  w.PutVec(s.body);
  w.PutVec(s.body_offset);
  w.PutVec(PackBodies(bodies));
  w.PutVec(c.first_sphere);
  w.PutVec(c.num_spheres);  // clumps are sorted with their spheres
  w.PutVec(c.body);
  w.PutVec(c.mass);
  w.PutVec(c.inertia);
  w.Put(last_sort_step);
  w.PutVec(c.x);
  w.PutVec(c.v);
  w.PutVec(c.w);
  w.PutVec(c.ang_mom);
  w.PutVec(c.f);
  w.PutVec(c.t);
  w.PutVec(PackQ(c.q));
  w.PutVec(x_at_build);
  w.PutVec(wall_offset_at_build);
  w.PutVec(thread_begin);
  PutList(w, pairs);
  PutList(w, wall_pairs);
  w.PutVec(body_id);
  w.PutVec(removed);
  // (None when bodies were added since the last build: their rebuild is due.)
  w.PutVec(wall_gap.size() == s.size() ? wall_gap : std::vector<double>{});
  const bool ok = w.ok();
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    return Status::IoError("cannot write " + tmp + ": " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return Status::IoError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  return Status::Ok();
}

Status Engine::LoadCheckpoint(const std::string& path, bool bodies_added) {
  if (!initialized) return Status::FailedPrecondition("checkpoint: Initialize() first");
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Status::IoError("cannot open " + path + ": " + std::strerror(errno));
  ByteReader r(f);
  char magic[8];
  for (char& ch : magic) r.Get(ch);
  const bool v4 = r.ok() && std::memcmp(magic, kMagicV4, 8) == 0;
  const bool v5 = r.ok() && std::memcmp(magic, kMagicV5, 8) == 0;
  if (!r.ok() || (!v4 && !v5 && std::memcmp(magic, kMagic, 8) != 0)) {
    std::fclose(f);
    return Status::InvalidArgument(path + ": not a demsvc checkpoint");
  }
  uint64_t ns = 0, nc = 0, nw = 0, np = 0, nb = bodies.size();
  r.Get(ns);
  r.Get(nc);
  r.Get(nw);
  r.Get(np);
  int64_t next_id = static_cast<int64_t>(nb);
  double saved_skin = skin;  // (version 4 files were always loaded with their own)
  if (!v4) {
    r.Get(nb);
    r.Get(next_id);
    r.Get(saved_skin);
  }
  // Sinks may have removed bodies since the set-up: a version 5 file may hold fewer, made by a
  // set-up that added as many bodies as this one (nothing adds bodies but the set-up and the
  // caller, who adds them again before loading).
  const bool fewer_ok = !v4 && next_id == next_body_id && ns <= s.size() && nc <= c.size() &&
                        nb <= bodies.size();
  // Bodies added since the set-up (a factory's), when the caller says there may be: any
  // number more, all checked for consistency below.
  const bool grown_ok = bodies_added && !v4 && next_id >= next_body_id && nb <= 100000000 &&
                        ns <= 1000000000 && nc <= ns;
  if (!(fewer_ok || grown_ok || (ns == s.size() && nc == c.size() && nb == bodies.size() &&
                     next_id == next_body_id)) ||
      nw != walls.size() || np != prims.size()) {
    std::fclose(f);
    return Status::InvalidArgument(
        path + ": checkpoint holds " + std::to_string(ns) + " spheres, " + std::to_string(nc) +
        " clumps, " + std::to_string(nw) + " walls (of " + std::to_string(next_id) +
        " bodies added); this simulation has " + std::to_string(s.size()) + ", " +
        std::to_string(c.size()) + ", " + std::to_string(walls.size()) + " (of " +
        std::to_string(next_body_id) + ") (build it with the same set-up first)");
  }
  // Read over the live state, keeping a copy to put back if the file turns out to be bad, so
  // that a failed load leaves the simulation as it was.
  auto live = [this] {
    return std::tie(time, dt, step, builds, last_sort_step, s, c, bodies, x_at_build,
                    wall_gap, wall_offset_at_build, thread_begin, pairs, wall_pairs, body_id,
                    next_body_id, removed, group_values, group_index, stats_acc);
  };
  const auto backup = std::apply([](auto&... v) { return std::make_tuple(v...); }, live());
  const long num_bodies = static_cast<long>(nb);
  double saved_dt = 0;
  int32_t saved_threads = 0;
  r.Get(time);
  r.Get(step);
  r.Get(saved_dt);
  r.Get(builds);
  r.Get(saved_threads);
  uint8_t pending = 0;
  r.Get(pending);
  const long n = static_cast<long>(ns), m = static_cast<long>(nc);
  r.GetVec(s.p, n);
  r.GetVec(s.k, n);
  r.GetVec(s.load, n);
  r.GetVec(s.offset, n);
  r.GetVec(s.mass, n);
  r.GetVec(s.inv_mass, n);
  r.GetVec(s.inv_inertia, n);
  r.GetVec(s.clump, n);
  r.GetVec(s.body, n);
  r.GetVec(s.body_offset, n);
  if (v4) {
    std::vector<RawBodyRef> raw;
    r.GetVec(raw, num_bodies);
    UnpackRawBodies(raw, &bodies);
  } else {
    std::vector<std::array<int32_t, 3>> packed;
    r.GetVec(packed, num_bodies);
    UnpackBodies(packed, &bodies);
  }
  r.GetVec(c.first_sphere, m);
  r.GetVec(c.num_spheres, m);
  r.GetVec(c.body, m);
  r.GetVec(c.mass, m);
  r.GetVec(c.inertia, m);
  r.Get(last_sort_step);
  r.GetVec(c.x, m);
  r.GetVec(c.v, m);
  r.GetVec(c.w, m);
  r.GetVec(c.ang_mom, m);
  r.GetVec(c.f, m);
  r.GetVec(c.t, m);
  std::vector<std::array<double, 4>> q;
  r.GetVec(q, m);
  r.GetVec(x_at_build, n);
  r.GetVec(wall_offset_at_build, static_cast<long>(nw));
  r.GetVec(thread_begin);
  const bool lists_ok = GetList(r, pairs, n, n) &&
                        GetList(r, wall_pairs, n, static_cast<long>(np));
  if (v4) {
    body_id.resize(num_bodies);
    for (long b = 0; b < num_bodies; ++b) body_id[b] = static_cast<int>(b);
    removed.clear();
  } else {
    r.GetVec(body_id, num_bodies);
    r.GetVec(removed);
  }
  // The wall gaps: a version 5 build listed every primitive within the skin of a surface, so
  // that is every sphere's gap; a later one's lie between 0 (spheres added since that build,
  // whose rebuild is due) and kWallGapSkins of its skin.
  bool gaps_ok = true;
  if (v4 || v5) {
    wall_gap.assign(n, saved_skin);
  } else {
    r.GetVec(wall_gap);
    gaps_ok = wall_gap.empty() || static_cast<long>(wall_gap.size()) == n;
    for (double g : wall_gap) gaps_ok &= g >= 0 && g <= kWallGapSkins * saved_skin;
  }
  bool ranges_ok = thread_begin.empty() || (thread_begin.front() == 0 && thread_begin.back() == n);
  for (size_t t = 1; t < thread_begin.size(); ++t) ranges_ok &= thread_begin[t] >= thread_begin[t - 1];
  const bool finite =
      std::isfinite(time) && std::isfinite(saved_dt) && AllFinite(s.p) &&
      KinematicsFinite(s.k) && AllFinite(s.load) && AllFinite(s.offset) && AllFinite(s.mass) &&
      AllFinite(s.inv_mass) && AllFinite(s.inv_inertia) && AllFinite(s.body_offset) &&
      AllFinite(c.mass) && AllFinite(c.inertia) && AllFinite(c.x) &&
      AllFinite(c.v) && AllFinite(c.w) && AllFinite(c.ang_mom) && AllFinite(c.f) &&
      AllFinite(c.t) && AllFinite(q) && AllFinite(wall_offset_at_build);
  // (x_at_build may hold +inf, "rebuild at the next step"; never NaN, which no move exceeds.)
  bool build_ok = true;
  for (const Vec3& v : x_at_build)
    build_ok &= !(std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z));
  // Bodies added mid-run may be of groups the set-up had none of.
  if (grown_ok && r.ok())
    for (const SphereKin& kin : s.k)
      if (kin.group >= 0 && kin.group <= 1000) AddGroup(kin.group);
  if (grown_ok) next_body_id = static_cast<int>(next_id);
  const bool ok = lists_ok && ranges_ok && gaps_ok && r.ok() && r.at_end() && saved_dt > 0 &&
                  finite && build_ok && ConsistentBodies(*this, next_id);
  static_assert(std::is_trivially_copyable_v<SinkCount>);
  std::fclose(f);
  if (!ok) {
    live() = backup;
    return Status::InvalidArgument(path + ": checkpoint is truncated or corrupt");
  }
  IndexWallRows();
  for (long k = 0; k < m; ++k) c.q[k] = Eigen::Quaterniond(q[k][0], q[k][1], q[k][2], q[k][3]);
  dt = saved_dt;
  half_kick_pending = pending != 0;
  // Another thread count: keep the lists, re-balance the loop (results then agree within the
  // thread tolerance, not bit for bit).
  if (saved_threads != threads || static_cast<int>(thread_begin.size()) != threads + 1) {
    BalanceThreads();
  }
  ResetPairBuffers(n);
  // Lists built with another skin (a set-up with other options) are not valid for this one's:
  // every sphere counts as moved, so the next step rebuilds them (histories kept).
  // The gaps were of that skin too: none, until that rebuild.
  if (saved_skin != skin) {
    std::fill(x_at_build.begin(), x_at_build.end(),
              Vec3{std::numeric_limits<double>::infinity(), 0, 0});
    wall_gap.clear();
  }
  move_blocks.Invalidate();  // assigned again from the loaded x_at_build
  UpdateWalls(time);
  return Status::Ok();
}

}  // namespace dem
