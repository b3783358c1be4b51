// IK on random reachable poses (FK of random in-limit configurations), random seeds.
// Floor (issue 5): median ≤ 1 ms, ≥ 99.5 % solved to 0.1 mm / 0.001 rad (Panda, UR5).
// Also the shipped youBot (5 DoF, arm group) and the Panda with joint 3 or 7 held fixed and
// stepped (PR2-style free angle). Closed form (robot::AnalyticIk) for the shipped UR5 and Panda
// (q7 the seed's), beside the numeric solver on the same poses as baseline: the counters give
// both medians and their ratio.
//   ./build/release/bench/bench_ik
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/robot/analytic_ik.hpp"
#include "pickplan/robot/ik.hpp"
#include "pickplan/robot/srdf.hpp"

namespace {

using namespace pickplan;
using namespace pickplan::robot;

void run(benchmark::State& st, const char* file, const char* tip, bool shipped = false,
         int free_joint = -1) {
  const auto path =
      std::filesystem::path(shipped ? PICKPLAN_SOURCE_DIR "/data" : PICKPLAN_SHARED_DATA) / file;
  if (!std::filesystem::exists(path)) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto m = load_urdf(path);
  std::vector<int> arm;  // the shipped robots: IK on the SRDF's "arm" group
  if (shipped) {
    auto srdf_path = path;
    const Srdf srdf = load_srdf(srdf_path.replace_extension(".srdf"), &m);
    for (int j : group_joints(srdf, m, "arm")) arm.push_back(m.joints[j].q_index);
  }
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
    s.joints = arm;
    s.free_joint = free_joint;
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

// Closed form against numeric IK on the same 1,000 poses (random seeds; the Panda's seed
// carries the pose's own q7, the closed form's free parameter).
void run_analytic(benchmark::State& st, const char* name, const char* tip) {
  const auto path = std::filesystem::path(PICKPLAN_SOURCE_DIR "/data/robots") / name / (std::string(name) + ".urdf");
  const auto m = load_urdf(path);
  const int link = m.find_link(tip);
  const auto ik = AnalyticIk::make(m, link);
  if (!ik) {
    st.SkipWithError("no closed form");
    return;
  }
  RobotData d(m);
  Rng rng(11);
  std::vector<Pose> targets;
  std::vector<std::vector<double>> seeds;
  for (int i = 0; i < 1000; ++i) {
    const auto q = random_configuration(m, rng);
    forward_kinematics(m, d, q);
    targets.push_back(d.link_poses[link]);
    seeds.push_back(random_configuration(m, rng));
    if (ik->free_joint() >= 0) seeds.back()[ik->free_joint()] = q[ik->free_joint()];
  }
  std::vector<double> out(AnalyticIk::kMaxSolutions * m.dof());
  std::size_t i = 0, ok = 0, n = 0, sols = 0;
  std::vector<double> times;
  for (auto _ : st) {
    const Stopwatch w;
    const int k = ik->solve(targets[i % 1000], seeds[i % 1000], out);
    times.push_back(w.seconds());
    ok += k > 0;
    sols += static_cast<std::size_t>(k);
    ++i;
    ++n;
  }
  std::vector<double> numeric;
  for (std::size_t j = 0; j < 1000; ++j) {
    IkSettings s;
    s.seed = j;
    numeric.push_back(solve_ik(m, d, link, targets[j], seeds[j], s).time_s);
  }
  std::sort(times.begin(), times.end());
  std::sort(numeric.begin(), numeric.end());
  st.counters["solved_pct"] = 100.0 * static_cast<double>(ok) / static_cast<double>(n);
  st.counters["solutions"] = static_cast<double>(sols) / static_cast<double>(n);
  st.counters["median_us"] = 1e6 * times[times.size() / 2];
  st.counters["numeric_median_us"] = 1e6 * numeric[numeric.size() / 2];
  st.counters["speedup"] = numeric[numeric.size() / 2] / times[times.size() / 2];
}

void BM_AnalyticIkUr5(benchmark::State& st) { run_analytic(st, "ur5", "tool0"); }
void BM_AnalyticIkPanda(benchmark::State& st) { run_analytic(st, "panda", "panda_link8"); }
BENCHMARK(BM_AnalyticIkUr5)->Iterations(20000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AnalyticIkPanda)->Iterations(20000)->Unit(benchmark::kMicrosecond);

void BM_IkPanda(benchmark::State& st) { run(st, "robots/panda/panda.urdf", "panda_link8"); }
void BM_IkUr5(benchmark::State& st) { run(st, "robots/ur5/ur5.urdf", "tool0"); }
void BM_IkYoubot(benchmark::State& st) {
  run(st, "robots/youbot/youbot.urdf", "gripper_tcp", true);
}
void BM_IkPandaFree3(benchmark::State& st) {
  run(st, "robots/panda/panda.urdf", "panda_link8", true, 2);
}
void BM_IkPandaFree7(benchmark::State& st) {
  run(st, "robots/panda/panda.urdf", "panda_link8", true, 6);
}
BENCHMARK(BM_IkPanda)->Iterations(5000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkUr5)->Iterations(5000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkYoubot)->Iterations(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkPandaFree3)->Iterations(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkPandaFree7)->Iterations(1000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
