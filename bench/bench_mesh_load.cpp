// Load + validate + index (Embree BVH for rays, double BVH for distances) of real meshes.
// Floor (issue 2): 3DBenchy (225k triangles, 3MF) loaded, validated and indexed in < 1 s.
//   ./build/release/bench/bench_mesh_load
#include <benchmark/benchmark.h>

#include <filesystem>

#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/raycaster.hpp"
#include "pickplan/geometry/validate.hpp"

namespace {

using namespace pickplan::geometry;
const std::filesystem::path kData = PICKPLAN_SHARED_DATA;

void load_validate_index(benchmark::State& state, const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) {
    state.SkipWithError(("missing " + file.string()).c_str());
    return;
  }
  double t_load = 0, t_validate = 0, t_rays = 0, t_bvh = 0;
  std::size_t tris = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto loaded = load_mesh(file);
    const auto t1 = std::chrono::steady_clock::now();
    const auto report = validate_mesh(loaded.mesh);
    const auto t2 = std::chrono::steady_clock::now();
    RayCaster rays(loaded.mesh);
    const auto t3 = std::chrono::steady_clock::now();
    MeshBvh bvh(loaded.mesh);
    const auto t4 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(report.watertight);
    benchmark::DoNotOptimize(bvh.num_nodes());
    tris = loaded.mesh.num_triangles();
    using S = std::chrono::duration<double>;
    t_load += S(t1 - t0).count();
    t_validate += S(t2 - t1).count();
    t_rays += S(t3 - t2).count();
    t_bvh += S(t4 - t3).count();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["triangles"] = static_cast<double>(tris);
  state.counters["load_ms"] = 1e3 * t_load / n;
  state.counters["validate_ms"] = 1e3 * t_validate / n;
  state.counters["embree_ms"] = 1e3 * t_rays / n;
  state.counters["bvh_ms"] = 1e3 * t_bvh / n;
  state.counters["total_ms"] = 1e3 * (t_load + t_validate + t_rays + t_bvh) / n;
}

void BM_Benchy_LoadValidateIndex(benchmark::State& s) {
  load_validate_index(s, kData / "objects/benchy/3DBenchy.3mf");
}
void BM_YcbMustard_LoadValidateIndex(benchmark::State& s) {
  load_validate_index(s, kData / "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj");
}
BENCHMARK(BM_Benchy_LoadValidateIndex)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_YcbMustard_LoadValidateIndex)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
