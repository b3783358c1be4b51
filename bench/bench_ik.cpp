// IK on random reachable poses (FK of random in-limit configurations), random seeds.
// Floor (issue 5): median ≤ 1 ms, ≥ 99.5 % solved to 0.1 mm / 0.001 rad.
//   ./build/release/bench/bench_ik
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>

#include "pickplan/core/rng.hpp"
#include "pickplan/robot/ik.hpp"

namespace {

using namespace pickplan;
using namespace pickplan::robot;

void run(benchmark::State& st, const char* file, const char* tip) {
  const auto path = std::filesystem::path(PICKPLAN_SHARED_DATA) / file;
  if (!std::filesystem::exists(path)) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto m = load_urdf(path);
  RobotData d(m);
  const int link = m.find_link(tip);
  Rng rng(11);
  auto random_q = [&] { return random_configuration(m, rng); };

  std::vector<Pose> targets;
  std::vector<std::vector<double>> seeds;
  for (int i = 0; i < 1000; ++i) {
    forward_kinematics(m, d, random_q());
    targets.push_back(d.link_poses[link]);
    seeds.push_back(random_q());
  }
  std::size_t i = 0, ok = 0, n = 0;
  std::vector<double> times;
  for (auto _ : st) {
    IkSettings s;
    s.seed = i;
    const auto r = solve_ik(m, d, link, targets[i % 1000], seeds[i % 1000], s);
    ok += r.status == Status::kOk;
    times.push_back(r.time_s);
    ++i;
    ++n;
  }
  std::sort(times.begin(), times.end());
  st.counters["solved_pct"] = 100.0 * static_cast<double>(ok) / static_cast<double>(n);
  st.counters["median_ms"] = 1e3 * times[times.size() / 2];
  st.counters["p99_ms"] = 1e3 * times[times.size() * 99 / 100];
}

void BM_IkPanda(benchmark::State& st) { run(st, "robots/panda/panda.urdf", "panda_link8"); }
void BM_IkUr5(benchmark::State& st) { run(st, "robots/ur5/ur5.urdf", "tool0"); }
BENCHMARK(BM_IkPanda)->Iterations(5000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkUr5)->Iterations(5000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
