// Closing simulation per grasp on a YCB mesh (issue 3 floors: parallel jaw ≤ 50 µs, Barrett
// ≤ 2 ms, five-finger ≤ 5 ms), the approach + closing that planners run, and the full
// evaluation (closing + fast ε, no volume).
//   ./build/release/bench/bench_closing
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "bench_support.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/evaluate.hpp"

namespace {

using namespace pickplan;

struct Setup {
  geometry::TriangleMesh mesh;
  geometry::MeshBvh bvh;
  grasp::ObjectFrameInfo info;
  std::vector<hand::Pose> poses;
};

// The YCB mustard bottle (15,728 triangles), or with `dense` 3DBenchy (225,154 triangles in
// a 6 cm boat: thousands of triangles under a pad).
const Setup* setup(bool dense = false) {
  static std::unique_ptr<Setup> cache[2];
  auto& s = cache[dense ? 1 : 0];
  if (!s) {
    const auto file = std::filesystem::path(PICKPLAN_SHARED_DATA) /
                      (dense ? "objects/benchy/3DBenchy.3mf"
                             : "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj");
    if (!std::filesystem::exists(file)) return nullptr;
    s = std::make_unique<Setup>();
    s->mesh = geometry::load_mesh(file).mesh;
    s->bvh = geometry::MeshBvh(s->mesh);
    s->info = grasp::object_frame_info(s->mesh);
    Rng rng(5);
    const auto box = s->mesh.bounds();
    for (int i = 0; i < 256; ++i) {  // TCP near the centre, random orientation
      const hand::Pose p = bench::random_pose_near(rng, box);
      s->poses.push_back(p);
    }
  }
  return s.get();
}

void BM_CloseParallelJaw(benchmark::State& st, const char* name, bool dense = false) {
  const Setup* s = setup(dense);
  if (s == nullptr) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto h = hand::load_hand(hand::shipped_hands().at(name));
  std::size_t i = 0, touched = 0;
  for (auto _ : st) {
    const auto r = hand::close_hand(h, s->mesh, s->bvh, s->poses[i++ % s->poses.size()]);
    touched += r.status == Status::kOk;
    benchmark::DoNotOptimize(r.contacts.size());
  }
  st.counters["two_fingers_touch"] = static_cast<double>(touched) / static_cast<double>(i);
}

void BM_EvaluateParallelJaw(benchmark::State& st) {
  const Setup* s = setup();
  if (s == nullptr) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto h = hand::load_hand(hand::shipped_hands().at("franka_hand"));
  grasp::GraspEvalSettings es;
  es.compute_volume = false;
  quality::QualityWorkspace ws;
  std::size_t i = 0, fc = 0;
  for (auto _ : st) {
    const auto e =
        grasp::evaluate_grasp(h, s->mesh, s->bvh, s->info, s->poses[i++ % s->poses.size()], es, ws);
    fc += e.valid;
  }
  st.counters["valid_fraction"] = static_cast<double>(fc) / static_cast<double>(i);
}

// Approach from 25 cm out toward the object's centre along a random direction, then close
// (approach_and_close, what the planners run per candidate).
void BM_ApproachAndClose(benchmark::State& st, const char* name, const char* preshape,
                         bool dense = false) {
  const Setup* s = setup(dense);
  if (s == nullptr) {
    st.SkipWithError("shared data missing");
    return;
  }
  const auto h = hand::load_hand(hand::shipped_hands().at(name));
  hand::ClosingSettings cs;
  cs.preshape = preshape;
  std::vector<hand::Pose> starts;
  for (const auto& p : s->poses) {
    hand::Pose q = p;
    q.translation() = s->mesh.bounds().center() - 0.25 * p.linear().col(2);
    starts.push_back(q);
  }
  std::size_t i = 0, touched = 0, steps = 0;
  for (auto _ : st) {
    const auto r = hand::approach_and_close(h, s->mesh, s->bvh, starts[i++ % starts.size()], cs);
    touched += r.status == Status::kOk;
    steps += r.steps;
    benchmark::DoNotOptimize(r.contacts.size());
  }
  st.counters["two_fingers_touch"] = static_cast<double>(touched) / static_cast<double>(i);
  st.counters["ca_steps"] = static_cast<double>(steps) / static_cast<double>(i);
}

BENCHMARK_CAPTURE(BM_CloseParallelJaw, franka_hand, "franka_hand")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CloseParallelJaw, soft_gripper, "soft_gripper")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CloseParallelJaw, franka_hand_3DBenchy, "franka_hand", true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, franka_hand, "franka_hand", "open")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, barrett_power_cylindrical, "barrett_bh8",
                  "power_cylindrical")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, barrett_power_cylindrical_3DBenchy, "barrett_bh8",
                  "power_cylindrical", true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, barrett_precision_tripod, "barrett_bh8", "precision_tripod")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, armar_power_spherical, "armar_hand", "power_spherical")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, armar_power_cylindrical, "armar_hand", "power_cylindrical")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, armar_precision_pinch, "armar_hand", "precision_pinch")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ApproachAndClose, armar_hook, "armar_hand", "hook")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CloseParallelJaw, robotiq_2f85, "robotiq_2f85")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EvaluateParallelJaw)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
