// Robust ε per grasp (issue 3: 25 samples of 5 mm / 0.05 rad hand and object pose error and
// σ_μ = 0.1, each re-closing the hand) on a YCB mesh, against one plain evaluation in the
// same run.
//   ./build/release/bench/bench_robust
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <map>

#include "bench_support.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/robust.hpp"

namespace {

using namespace pickplan;

struct Setup {
  geometry::TriangleMesh mesh;
  geometry::MeshBvh bvh;
  grasp::ObjectFrameInfo info;
  hand::HandModel hand;
  std::vector<hand::Pose> poses;  ///< valid nominal grasps
};

grasp::GraspEvalSettings eval_settings() {
  grasp::GraspEvalSettings es;
  es.compute_volume = false;
  return es;
}

const Setup* setup() {
  static std::unique_ptr<Setup> s;
  if (!s) {
    const auto file = std::filesystem::path(PICKPLAN_SHARED_DATA) /
                      "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj";
    if (!std::filesystem::exists(file)) return nullptr;
    s = std::make_unique<Setup>();
    s->mesh = geometry::load_mesh(file).mesh;
    s->bvh = geometry::MeshBvh(s->mesh);
    s->info = grasp::object_frame_info(s->mesh);
    s->hand = hand::load_hand(hand::shipped_hands().at("franka_hand"));
    // TCP near the centre with a random orientation (as bench_closing); keep the valid ones.
    Rng rng(5);
    const auto box = s->mesh.bounds();
    quality::QualityWorkspace ws;
    while (s->poses.size() < 64) {
      const hand::Pose p = bench::random_pose_near(rng, box);
      if (grasp::evaluate_grasp(s->hand, s->mesh, s->bvh, s->info, p, eval_settings(), ws).valid) {
        s->poses.push_back(p);
      }
    }
  }
  return s.get();
}

std::map<std::string, std::pair<double, double>> g_us;  // name -> (real, CPU) µs per call

void BM_EvaluateOnce(benchmark::State& st) {
  const Setup* s = setup();
  if (s == nullptr) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto es = eval_settings();
  quality::QualityWorkspace ws;
  std::size_t i = 0;
  for (auto _ : st) {
    const auto e =
        grasp::evaluate_grasp(s->hand, s->mesh, s->bvh, s->info, s->poses[i++ % 64], es, ws);
    benchmark::DoNotOptimize(e.quality.epsilon);
  }
}

void BM_RobustEpsilon(benchmark::State& st) {
  const Setup* s = setup();
  if (s == nullptr) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto es = eval_settings();
  grasp::RobustSettings rs;  // defaults: 25 samples, 5 mm / 0.05 rad, σ_μ = 0.1
  rs.threads = static_cast<int>(st.range(0));
  grasp::RobustWorkspace ws;
  std::size_t i = 0;
  double fc = 0, eps_sum = 0;
  for (auto _ : st) {
    rs.seed = i;
    const auto r =
        grasp::robust_epsilon(s->hand, s->mesh, s->bvh, s->info, s->poses[i++ % 64], es, rs, ws);
    fc += r.fc_fraction;
    eps_sum += r.mean_epsilon;
  }
  st.counters["fc_fraction"] = fc / static_cast<double>(i);
  st.counters["robust_eps"] = eps_sum / static_cast<double>(i);
}

BENCHMARK(BM_EvaluateOnce)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
BENCHMARK(BM_RobustEpsilon)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      g_us[r.benchmark_name()] = {r.GetAdjustedRealTime(), r.GetAdjustedCPUTime()};
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

// The run whose name starts with `prefix` (names gain /process_time, /real_time); with
// --benchmark_repetitions the median.
std::pair<double, double> find_run(const std::string& prefix) {
  std::pair<double, double> found{0, 0};
  for (const auto& [name, t] : g_us) {
    if (name.rfind(prefix, 0) != 0) continue;
    if (name.ends_with("_median")) return t;
    if (found.first == 0 && !name.ends_with("_mean") && !name.ends_with("_stddev") &&
        !name.ends_with("_cv")) {
      found = t;
    }
  }
  return found;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const auto once = find_run("BM_EvaluateOnce");
  if (once.first > 0) {
    std::printf("\nfranka_hand on the YCB mustard bottle, 64 valid grasps, 25 samples each\n");
    std::printf("%-26s %12s %12s %16s\n", "", "real (us)", "CPU (us)", "CPU x one eval");
    std::printf("%-26s %12.1f %12.1f %16.1f\n", "one evaluation", once.first, once.second, 1.0);
    for (const char* t : {"1", "2"}) {
      const auto r = find_run(std::string("BM_RobustEpsilon/") + t + "/");
      if (r.first > 0) {
        std::printf("%-26s %12.1f %12.1f %16.1f\n",
                    (std::string("robust eps, ") + t + " thread(s)").c_str(), r.first, r.second,
                    r.second / once.second);
      }
    }
  }
  benchmark::Shutdown();
  return 0;
}
