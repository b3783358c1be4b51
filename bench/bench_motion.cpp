// Where a motion query's time goes on the Panda's MBM problems: the checkers' scene setup
// (sphere checker, FCL), RRT-Connect on the sphere checker beside OMPL's RRTConnect on FCL
// meshes (same problems, same run: the ratio is printed), simplification and time
// parameterization. The full per-problem benchmark is `pickplan bench motion`.
// PICKPLAN_BENCH_PROBLEMS=N problems per scene type (default 5).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/motion/benchmark.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"

namespace {

using namespace pickplan;
namespace fs = std::filesystem;
const fs::path kData = PICKPLAN_SHARED_DATA;

struct Problem {
  collision::Scene scene;
  collision::MotionPlanRequest req;
};

struct World {
  motion::PlanningRobot robot;
  std::vector<Problem> problems;
  fs::path tmp;
  ~World() {
    std::error_code ec;
    fs::remove_all(tmp, ec);
  }
};

World& world() {
  static World w = [] {
    World x;
    x.robot = motion::load_planning_robot(kData / "robots/panda/panda.urdf",
                                          kData / "robots/panda/panda.srdf");
    x.tmp = fs::temp_directory_path() / ("pickplan-bench-motion-" + std::to_string(::getpid()));
    fs::create_directories(x.tmp);
    const std::string cmd = "tar -xjf '" + (kData / "motion/mbm/panda_problems.tar.bz2").string() +
                            "' -C '" + x.tmp.string() + "'";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "cannot extract MBM problems\n");
    const int per = std::getenv("PICKPLAN_BENCH_PROBLEMS")
                        ? std::atoi(std::getenv("PICKPLAN_BENCH_PROBLEMS"))
                        : 5;
    std::map<std::string, int> taken;
    for (const auto& p : motion::find_bench_problems(x.tmp, "panda")) {
      if (taken[p.scene]++ >= per) continue;
      x.problems.push_back({collision::load_planning_scene(p.scene_file),
                            collision::load_motion_plan_request(p.request_file, x.robot.model)});
    }
    return x;
  }();
  return w;
}

std::map<std::string, double> g_us;  // benchmark name → median µs per problem

collision::SphereCheckerSettings sphere_settings() {
  collision::SphereCheckerSettings s;
  if (const char* e = std::getenv("PICKPLAN_BENCH_GRID")) s.grid_cell = std::atof(e);
  return s;
}

void BM_SphereSetScene(benchmark::State& st) {
  World& w = world();
  collision::SphereChecker c(w.robot.model, w.robot.spheres, {}, w.robot.acm, sphere_settings());
  std::size_t i = 0;
  for (auto _ : st) c.set_scene(w.problems[i++ % w.problems.size()].scene);
}
void BM_FclSetScene(benchmark::State& st) {
  World& w = world();
  collision::FclChecker c(w.robot.model, w.robot.links, {});
  std::size_t i = 0;
  for (auto _ : st) c.set_scene(w.problems[i++ % w.problems.size()].scene);
}

// One pass over every problem per iteration: setup + plan (+ simplify + TP when asked).
void plan_all(benchmark::State& st, const char* planner, bool exact_only, bool post) {
  World& w = world();
  collision::SphereChecker sphere(w.robot.model, w.robot.spheres, {}, w.robot.acm, sphere_settings());
  collision::FclChecker fcl(w.robot.model, w.robot.links, {});
  auto p = motion::make_planner(planner);
  std::size_t solved = 0, runs = 0;
  std::vector<double> times;  // per problem, setup + plan (+ post), s
  for (auto _ : st) {
    times.clear();
    for (const Problem& pr : w.problems) {
      const Stopwatch watch;
      if (!exact_only) sphere.set_scene(pr.scene);
      fcl.set_scene(pr.scene);
      motion::PlanningContext ctx{&w.robot.model, exact_only ? static_cast<collision::CollisionChecker*>(&fcl) : &sphere,
                                  exact_only ? nullptr : &fcl};
      motion::MotionRequest mr{pr.req.start, {pr.req.goal}, {}, {}};
      motion::PlannerSettings s;
      s.budget_s = 10;
      if (const char* e = std::getenv("PICKPLAN_BENCH_RANGE")) s.range = std::atof(e);
      if (const char* e = std::getenv("PICKPLAN_BENCH_LAZY")) s.lazy_states = std::atoi(e);
      const auto r = p->plan(ctx, mr, s);
      ++runs;
      if (r.status == motion::PlanStatus::kSolved) {
        ++solved;
        if (post) {
          const auto sr = p->simplify(ctx, {}, r.path, {});
          benchmark::DoNotOptimize(motion::time_parameterize(ctx, {}, sr.path, {}));
        }
      }
      times.push_back(r.status == motion::PlanStatus::kSolved ? watch.seconds() : 1e9);
    }
  }
  std::sort(times.begin(), times.end());
  st.counters["median_us"] = 1e6 * times[times.size() / 2];
  st.counters["p95_us"] = 1e6 * times[times.size() * 95 / 100];
  st.counters["solved"] = static_cast<double>(solved) / std::max<std::size_t>(1, runs);
  st.counters["us_per_problem"] = benchmark::Counter(
      static_cast<double>(runs), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
void BM_RrtcPlan(benchmark::State& st) { plan_all(st, "rrtc", false, false); }
void BM_RrtcPlanSimplifyTp(benchmark::State& st) { plan_all(st, "rrtc", false, true); }
void BM_OmplRrtConnectFcl(benchmark::State& st) { plan_all(st, "ompl:RRTConnect", true, false); }

BENCHMARK(BM_SphereSetScene)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FclSetScene)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RrtcPlan)->Unit(benchmark::kMillisecond)->MinTime(1);
BENCHMARK(BM_RrtcPlanSimplifyTp)->Unit(benchmark::kMillisecond)->MinTime(1);
BENCHMARK(BM_OmplRrtConnectFcl)->Unit(benchmark::kMillisecond)->Iterations(1);

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const auto it = r.counters.find("median_us");
      if (it != r.counters.end()) g_us[r.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (!fs::exists(kData / "robots/panda/panda.urdf") ||
      !fs::exists(kData / "motion/mbm/panda_problems.tar.bz2")) {
    std::fprintf(stderr, "bench_motion: needs the shared data at %s; nothing measured\n",
                 kData.c_str());
    return 2;
  }
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  const double ours = g_us["BM_RrtcPlan/min_time:1.000"], base = g_us["BM_OmplRrtConnectFcl/iterations:1"];
  if (ours > 0 && base > 0)
    std::printf("\nmedian per problem: RRT-Connect (spheres) %.1f us, OMPL RRTConnect (FCL) %.1f us: %.0fx\n",
                ours, base, base / ours);
  benchmark::Shutdown();
  return 0;
}
