// The sphere-sphere contact loop of one thread, written once for every lane width.
//
// Per thread, over its contiguous range of owners: pass 1 (branch-free) collects the list
// pairs that touch into a block; pass 2 runs the contacts of the block kLanes at a time through
// HertzMindlinLanes. A group falls back to one contact at a time through HertzMindlin when a
// lane needs what the lane kernel does not do (EPSD rolling, a rolling model other than the
// run's usual one, spheres without a species). Forces on the thread's own owners go straight
// into the main array; those on partners owned by another thread (anywhere in its range: a
// pair of two sizes belongs to the larger sphere) into the thread's buffer, whose written
// entries Engine::PairForces adds in a fixed order after the loop.
// Contacts are applied in list order whatever kLanes, so every width gives the same bits.
//
// No include guard: included by pair_forces.cc once per instruction set, after lanes-inl.h
// and hertz_mindlin_lanes-inl.h, into the same DEMSVC_SIMD_NS (see lanes-inl.h).

namespace dem {
namespace DEMSVC_SIMD_NS {
namespace {


// Touching list pairs gathered before they are computed: enough for the lanes to stay full,
// few enough that the owners' data is still in L1 when pass 2 reads it.
constexpr int kBlock = 64;
// How many list pairs ahead pass 1 asks for partner positions. (It asks for a touching
// partner's velocities and load as it finds it: pass 2 used to, four groups of lanes ahead,
// which left the first four groups of every block unprefetched; 100k spheres: pair loop
// 13-16 % faster, 20k within noise.)
constexpr int kPass1Ahead = 96;

class PairLoop {
 public:
  PairLoop(Engine& e, int tid)
      : e_(e),
        main_(e.s.load.data()),
        mine_(e.threads > 1 ? e.buf[tid].data() : e.s.load.data()),
        flag_(e.threads > 1 ? e.buf_flag[tid].data() : nullptr),
        touched_(e.threads > 1 ? &e.buf_touched[tid] : nullptr),
        kin_(e.s.k.data()),
        pos_(e.s.p.data()),
        other_(e.pairs.other.data()),
        hist_(e.pairs.hist.data()),
        rolling_(e.with_rolling ? e.pairs.rolling.data() : nullptr),
        species_(e.species_table.data()),
        ns_(e.num_species),
        nm_(e.num_mat),
        i0_(e.thread_begin[tid]),
        i1_(e.thread_begin[tid + 1]),
        dt_(e.dt),
        tensile_(e.opt.allow_tensile_normal),
        stats_(e.stats_requested ? &e.stats_acc[tid] : nullptr),
        records_(e.records_valid ? &e.records[tid] : nullptr),
        periodic_(e.periodic.any()) {}

  // Computes the touching pairs (k[q], owner i[q]), q < m.
  [[gnu::always_inline]] void Run(const int* k, const int* i, int m) {
    int q = 0;
    switch (e_.lane_rolling) {
      case RollingModel::kNone: q = Lanes<RollingModel::kNone>(k, i, m); break;
      case RollingModel::kCdt: q = Lanes<RollingModel::kCdt>(k, i, m); break;
      case RollingModel::kCdtLiggghts: q = Lanes<RollingModel::kCdtLiggghts>(k, i, m); break;
      case RollingModel::kEpsd: break;
    }
    for (; q < m; ++q) One(k[q], i[q]);
  }

  int contacts() const { return contacts_; }

 private:
  template <RollingModel kRolling>
  [[gnu::always_inline]] int Lanes(const int* k, const int* i, int m) {
    int q = 0;
    for (; q + kLanes <= m; q += kLanes) {
      // Not value-initialised: every lane of every member is set below (zeroing it cost a
      // 2 KB `rep stos` per group at 8 lanes).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
      LaneContactIn<Pack> in;
      bool ok = true;
      int pair_index[kLanes];
      bool one_pair = true;  // every lane the same material pair (a run of one material)
      for (int l = 0; l < kLanes; ++l) {
        const int kk = k[q + l], a = i[q + l], b = other_[kk];
        const SpherePos& pa = pos_[a];
        const SpherePos& pb = pos_[b];
        const SphereKin& ka = kin_[a];
        const SphereKin& kb = kin_[b];
        pair_index[l] = ka.mat * nm_ + kb.mat;
        one_pair &= pair_index[l] == pair_index[0];
        ok &= (ka.species >= 0) & (kb.species >= 0);
        const SpeciesPair& sp = species_[std::max(ka.species, 0) * ns_ + std::max(kb.species, 0)];
        const Vec3 d = Separation(pa.x, pb.x);
        in.d.x[l] = d.x;
        in.d.y[l] = d.y;
        in.d.z[l] = d.z;
        in.rs[l] = pa.r + pb.r;
        in.r_i[l] = pa.r;
        in.r_j[l] = pb.r;
        in.r_eff[l] = sp.r_eff;
        in.m_eff[l] = sp.m_eff;
        Put(in.v_i, l, ka.v);
        Put(in.w_i, l, ka.w);
        Put(in.v_j, l, kb.v);
        Put(in.w_j, l, kb.w);
        Put(in.shear, l, hist_[kk].shear);
      }
      if (one_pair) {
        const PairCoeffs& pc = e_.pair_table[pair_index[0]];
        ok &= pc.rolling == kRolling;
        in.e_star = Splat(pc.e_star);
        in.g_star = Splat(pc.g_star);
        in.damp = Splat(pc.damp);
        in.damp_t = Splat(pc.damp_ratio_t);
        in.mu_s = Splat(pc.mu_s);
        in.mu_r = Splat(pc.mu_r);
      } else {
        for (int l = 0; l < kLanes; ++l) {
          const PairCoeffs& pc = e_.pair_table[pair_index[l]];
          ok &= pc.rolling == kRolling;
          in.e_star[l] = pc.e_star;
          in.g_star[l] = pc.g_star;
          in.damp[l] = pc.damp;
          in.damp_t[l] = pc.damp_ratio_t;
          in.mu_s[l] = pc.mu_s;
          in.mu_r[l] = pc.mu_r;
        }
      }
#pragma GCC diagnostic pop
      if (!ok) {  // a lane the lane kernel cannot do (never in a run of one particle kind)
        for (int l = 0; l < kLanes; ++l) One(k[q + l], i[q + l]);
        continue;
      }
      LaneContactOut<Pack> out;
      HertzMindlinLanes<kRolling>(in, dt_, tensile_, out);
      // Out of the lanes through whole-pack stores read back one double at a time: building
      // a lane's Vec3 straight from the packs let GCC load two lanes' halves with one 16-byte
      // load across two stores, which stalls store-to-load forwarding (11 % of the loop).
      alignas(8 * kLanes) double o[kOutRows][kLanes];
      Store(o, kShear, out.shear);
      Store(o, kForce, out.force);
      Store(o, kTorqueI, out.torque_i);
      Store(o, kTorqueJ, out.torque_j);
      Store(o, kFt, out.ft);
      Store(o, kN, out.n);
      *reinterpret_cast<Pack*>(o[kFn]) = out.fn;
      *reinterpret_cast<Pack*>(o[kOverlap]) = out.overlap;
      for (int l = 0; l < kLanes; ++l) {
        const int kk = k[q + l], a = i[q + l], b = other_[kk];
        hist_[kk].shear = Load(o, kShear, l);
        const Vec3 force = Load(o, kForce, l);
        main_[a].f += force;
        main_[a].t += Load(o, kTorqueI, l);
        SphereLoad* dst = Dst(b);
        dst[b].f -= force;
        dst[b].t += Load(o, kTorqueJ, l);
        ++contacts_;
        if (stats_) {
          ContactForce cf;
          cf.force = force;
          cf.torque_i = Load(o, kTorqueI, l);
          cf.torque_j = Load(o, kTorqueJ, l);
          cf.fn = o[kFn][l];
          cf.ft = Load(o, kFt, l);
          Record(a, b, cf, Load(o, kN, l), o[kOverlap][l]);
        }
      }
    }
    return q;
  }

  // One contact through the general kernel.
  [[gnu::always_inline]] void One(int k, int a) {
    const int b = other_[k];
    const SpherePos& pa = pos_[a];
    const SpherePos& pb = pos_[b];
    const SphereKin& ka = kin_[a];
    const SphereKin& kb = kin_[b];
    const Vec3 d = Separation(pa.x, pb.x);
    const double rs = pa.r + pb.r;
    const double dist = std::sqrt(Norm2(d));
    ContactGeometry g;
    g.n = (1.0 / dist) * d;
    g.overlap = rs - dist;
    g.r_i = pa.r;
    g.r_j = pb.r;
    if (ka.species >= 0 && kb.species >= 0) {
      const SpeciesPair& sp = species_[ka.species * ns_ + kb.species];
      g.r_eff = sp.r_eff;
      g.m_eff = sp.m_eff;
    } else {
      const double* mass = e_.s.mass.data();
      g.r_eff = pa.r * pb.r / rs;
      g.m_eff = mass[a] * mass[b] / (mass[a] + mass[b]);
    }
    g.v_i = ka.v;
    g.w_i = ka.w;
    g.v_j = kb.v;
    g.w_j = kb.w;
    g.wall = false;
    ContactForce cf;
    HertzMindlin(e_.pair_table[ka.mat * nm_ + kb.mat], g, dt_, tensile_, hist_[k],
                 rolling_ ? rolling_ + k : nullptr, cf);
    Apply(a, b, cf, g.n, g.overlap);
  }

  // x_a - x_b, its nearest image in a periodic box.
  [[gnu::always_inline]] Vec3 Separation(Vec3 a, Vec3 b) const {
    const Vec3 d = a - b;
    return periodic_ ? e_.periodic.Image(d) : d;
  }

  // Where the partner's load goes: the main array when this thread owns it, else the buffer
  // (noting the partner the first time).
  [[gnu::always_inline]] SphereLoad* Dst(int b) {
    if (b >= i0_ && b < i1_) return main_;
    if (!flag_[b]) {
      flag_[b] = 1;
      touched_->push_back(b);
    }
    return mine_;
  }

  [[gnu::always_inline]] void Apply(int a, int b, const ContactForce& cf, Vec3 n, double overlap) {
    main_[a].f += cf.force;
    main_[a].t += cf.torque_i;
    SphereLoad* dst = Dst(b);
    dst[b].f -= cf.force;
    dst[b].t += cf.torque_j;
    ++contacts_;
    if (stats_) Record(a, b, cf, n, overlap);
  }

  // The contact's statistics and, when asked for, its record.
  [[gnu::noinline]] void Record(int a, int b, const ContactForce& cf, Vec3 n, double overlap) {
    (*stats_)[e_.PairType(kin_[a].group, kin_[b].group)].Add(cf, n, overlap);
    if (records_) {
      ContactRecord rec;
      rec.group_a = kin_[a].group;
      rec.group_b = kin_[b].group;
      rec.normal_force = {cf.fn * n.x, cf.fn * n.y, cf.fn * n.z};
      rec.tangential_force = {cf.ft.x, cf.ft.y, cf.ft.z};
      rec.overlap = overlap;
      records_->push_back(rec);
    }
  }


  [[gnu::always_inline]] static void Put(V3<Pack>& p, int l, Vec3 v) {
    p.x[l] = v.x;
    p.y[l] = v.y;
    p.z[l] = v.z;
  }
  // Rows of the lanes' output, one double per lane each.
  enum Row {
    kShear = 0, kForce = 3, kTorqueI = 6, kTorqueJ = 9, kFt = 12, kN = 15, kFn = 18,
    kOverlap = 19, kOutRows = 20
  };
  [[gnu::always_inline]] static void Store(double (*o)[kLanes], int row, const V3<Pack>& p) {
    *reinterpret_cast<Pack*>(o[row]) = p.x;
    *reinterpret_cast<Pack*>(o[row + 1]) = p.y;
    *reinterpret_cast<Pack*>(o[row + 2]) = p.z;
  }
  [[gnu::always_inline]] static Vec3 Load(const double (*o)[kLanes], int row, int l) {
    return {o[row][l], o[row + 1][l], o[row + 2][l]};
  }

  Engine& e_;
  SphereLoad* __restrict main_;
  SphereLoad* __restrict mine_;
  uint8_t* flag_;
  std::vector<int>* touched_;
  const SphereKin* __restrict kin_;
  const SpherePos* __restrict pos_;
  const int* __restrict other_;
  ContactHistory* __restrict hist_;
  Vec3* rolling_;
  const SpeciesPair* species_;
  const int ns_, nm_, i0_, i1_;
  const double dt_;
  const bool tensile_;
  std::vector<ContactAcc>* stats_;
  std::vector<ContactRecord>* records_;
  const bool periodic_;
  int contacts_ = 0;
};

// Pass 1 and pass 2 over thread `tid`'s owners; returns the number of contacts computed and
// leaves the buffered partners in e.buf_touched[tid]. kPeriodic: separations are
// taken as their nearest image (periodic.h).
template <bool kPeriodic>
int ThreadPairForcesOf(Engine& e, int tid) {
  PairLoop loop(e, tid);
  const int* __restrict other = e.pairs.other.data();
  const int* __restrict start = e.pairs.start.data();
  const SpherePos* __restrict pos = e.s.p.data();
  const SphereKin* kin = e.s.k.data();
  const SphereLoad* load = e.s.load.data();
  ContactHistory* __restrict hist = e.pairs.hist.data();
  uint8_t* __restrict active = e.pairs.active.data();
  Vec3* rolling = e.with_rolling ? e.pairs.rolling.data() : nullptr;
  std::vector<int> tk(2 * kBlock), ti(2 * kBlock);
  int m = 0;
  const int i0 = e.thread_begin[tid], i1 = e.thread_begin[tid + 1];
  const int last_pair = std::max(0, static_cast<int>(e.pairs.other.size()) - 1);
  for (int i = i0; i < i1; ++i) {
    const int k0 = start[i], k1 = start[i + 1];
    if (k0 == k1) continue;
    if (static_cast<int>(tk.size()) < m + k1 - k0) {
      tk.resize(m + k1 - k0);
      ti.resize(m + k1 - k0);
    }
    // Pass 1 (branch-free): which list pairs touch. Whether a pair touches is a coin toss in
    // a flowing packing, so branching on it here would mispredict about half the time.
    const SpherePos pa = pos[i];
    for (int k = k0; k < k1; ++k) {
      // The partner positions of rows a few owners on: in a system bigger than the cache they
      // come from memory (100k spheres: this load was 15 % of the loop, unprefetched).
      __builtin_prefetch(pos + other[std::min(k + kPass1Ahead, last_pair)]);
      const int b = other[k];
      const SpherePos& pb = pos[b];
      const double rs = pa.r + pb.r;
      const Vec3 d = kPeriodic ? e.periodic.Image(pa.x - pb.x) : pa.x - pb.x;
      const int t = Norm2(d) < rs * rs;
      // A touching partner's velocities and load are read in pass 2, a block later: ask for
      // them now (a pair that does not touch asks for the owner's, already in cache).
      const int want = t ? b : i;
      __builtin_prefetch(kin + want);
      __builtin_prefetch(load + want, 1);
      __builtin_prefetch(reinterpret_cast<const char*>(load + want + 1) - 1, 1);
      __builtin_prefetch(hist + k, 1);
      tk[m] = k;
      ti[m] = i;
      m += t;
      if (active[k] & !t) {  // a contact ended: its history ends with it
        hist[k] = ContactHistory{};
        if (rolling) rolling[k] = Vec3{};
      }
      active[k] = static_cast<uint8_t>(t);
    }
    if (m >= kBlock) {
      // Whole groups of lanes now; the rest waits for the next block.
      const int done = m - m % kLanes;
      loop.Run(tk.data(), ti.data(), done);
      for (int q = done; q < m; ++q) {
        tk[q - done] = tk[q];
        ti[q - done] = ti[q];
      }
      m -= done;
    }
  }
  loop.Run(tk.data(), ti.data(), m);
  return loop.contacts();
}

int ThreadPairForces(Engine& e, int tid) {
  return e.periodic.any() ? ThreadPairForcesOf<true>(e, tid) : ThreadPairForcesOf<false>(e, tid);
}

}  // namespace
}  // namespace DEMSVC_SIMD_NS
}  // namespace dem
