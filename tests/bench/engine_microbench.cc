// Google Benchmark micro-benchmarks: the contact kernel alone, one collapse step of the 20k
// column (settled column cached as by dem-bench), and one sphere-list build of the quick
// flume 0.3 s after the gate (the state cached as by dem-bench flume; DEMSVC_FLUME_STATE
// names another state file, e.g. the standard case's, with DEMSVC_FLUME_PRESET its preset).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>

#include "tests/bench/column_case.h"
#include "tests/bench/flume_case.h"
#include "worker/engine/hertz_mindlin.h"
#include "worker/engine/neighbor_list.h"

namespace {

void BM_HertzMindlinKernel(benchmark::State& state) {
  dem::PairCoeffs c;
  c.e_star = 1.4e7;
  c.g_star = 2.8e6;
  c.damp = dem::DampingFactor(0.4);
  c.mu_s = 0.42;
  c.mu_r = 0.05;
  c.rolling = dem::RollingModel::kCdtLiggghts;
  dem::ContactGeometry g{};
  g.n = {0, 0, 1};
  g.overlap = 1e-5;
  g.r_i = g.r_j = 0.002;
  g.r_eff = 0.001;
  g.m_eff = 3.5e-5;
  g.v_i = {0.01, 0.002, -0.01};
  g.w_i = {1, 2, 3};
  dem::ContactHistory h{};
  dem::ContactForce f;
  for (auto _ : state) {
    dem::HertzMindlin(c, g, 2e-5, false, h, nullptr, f);
    benchmark::DoNotOptimize(f);
    g.overlap += 1e-12;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_HertzMindlinKernel);

void BM_ColumnCollapseStep(benchmark::State& state) {
  dem::bench::ColumnOptions o;
  o.threads = static_cast<int>(state.range(0));
  o.verbose = false;
  const char* home = std::getenv("HOME");
  o.cache_dir = std::string(home ? home : "/tmp") + "/.cache/demsvc";
  auto col = dem::bench::BuildSettledColumn(o);
  if (!col.ok()) {
    state.SkipWithError(col.status().message().c_str());
    return;
  }
  dem::bench::RemoveGate(*col);
  for (auto _ : state) col->sim->Step();
  state.counters["sphere-steps/s"] = benchmark::Counter(
      static_cast<double>(col->sim->num_spheres()) * state.iterations(),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ColumnCollapseStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_FlumeSphereList(benchmark::State& state) {
  dem::bench::FlumeBenchOptions o;
  const char* preset = std::getenv("DEMSVC_FLUME_PRESET");
  o.spec.preset = preset ? preset : "quick";
  o.threads = static_cast<int>(state.range(0));
  o.verbose = false;
  const char* file = std::getenv("DEMSVC_FLUME_STATE");
  if (file) o.state_file = file;
  const char* home = std::getenv("HOME");
  o.cache_dir = std::string(home ? home : "/tmp") + "/.cache/demsvc";
  auto b = dem::bench::PrepareFlume(o);
  if (!b.ok()) {
    state.SkipWithError(b.status().message().c_str());
    return;
  }
  const dem::Snapshot snap = b->built.sim->TakeSnapshot();
  std::vector<dem::Vec3> x;
  std::vector<double> r;
  std::vector<int> clump;
  for (const dem::SphereState& s : snap.spheres) {
    x.push_back({s.position.x(), s.position.y(), s.position.z()});
    r.push_back(s.radius);
    clump.push_back(s.body);  // each body's spheres are one clump
  }
  const double skin = 0.5 * *std::min_element(r.begin(), r.end());  // the engine's default
  // Second argument: 0 the scalar candidate scan (what a CPU without AVX-512 runs), 1 the
  // widest here.
  const dem::SimdLevel simd = state.range(1) == 0 ? dem::SimdLevel::kSse2 : dem::SimdLevel::kAuto;
  dem::NeighborList a, c;
  dem::SphereListScratch scratch;
  long pairs = 0;
  for (auto _ : state) {
    dem::BuildSphereList(x, r, clump, skin, o.threads, false, c, &a, &scratch, simd);
    std::swap(a, c);
    pairs = static_cast<long>(c.size());
  }
  state.counters["pairs"] = static_cast<double>(pairs);
  state.counters["spheres"] = static_cast<double>(x.size());
}
BENCHMARK(BM_FlumeSphereList)
    ->ArgNames({"threads", "wide"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
