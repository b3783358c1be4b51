// IK on random reachable poses (FK of random in-limit configurations), random seeds.
// Floor (issue 5): median ≤ 1 ms, ≥ 99.5 % solved to 0.1 mm / 0.001 rad (Panda, UR5).
// Also the shipped youBot (5 DoF, arm group) and the Panda with joint 3 or 7 held fixed and
// stepped (PR2-style free angle).
//   ./build/release/bench/bench_ik
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>

#include "pickplan/core/rng.hpp"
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
