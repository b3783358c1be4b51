// Convex decomposition (geometry::convex_decomposition, default settings, no disk cache) of the
// shipped and shared parts as the parts scenario uses them (the CGAL parts scaled to 60 mm):
// pieces, volume error and time, beside the axis-aligned-only variant (oblique_cuts = false)
// measured in the same run as the baseline. 3DBenchy runs into the default 30 s budget.
//   ./build/release/bench/bench_convex
// Counters: pieces, err_pct (volume error, %), s (seconds); axis_pieces, axis_err_pct, axis_s
// for the baseline; s_ratio = s / axis_s.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "pickplan/geometry/convex_decomposition.hpp"
#include "pickplan/geometry/mesh_io.hpp"

namespace {

using namespace pickplan::geometry;
const std::filesystem::path kSource = PICKPLAN_SOURCE_DIR;
const std::filesystem::path kData = PICKPLAN_SHARED_DATA;

/// `size` > 0: scaled to that largest extent (m), as bench/scenarios/fdm_unloading_parts.yaml
/// uses the CGAL parts.
void decompose(benchmark::State& state, const std::filesystem::path& file, LengthUnit unit,
               double size = 0) {
  if (!std::filesystem::exists(file)) {
    state.SkipWithError(("missing " + file.string()).c_str());
    return;
  }
  MeshLoadSettings ls;
  ls.unit = unit;
  TriangleMesh mesh = load_mesh(file, ls).mesh;
  if (size > 0) mesh = mesh.scaled(size / mesh.bounds().extent().maxCoeff());
  ConvexDecompositionSettings s;
  s.use_cache = false;
  ConvexDecompositionSettings axis = s;
  axis.oblique_cuts = false;
  ConvexDecomposition cd, base;
  for (auto _ : state) {
    cd = convex_decomposition(mesh, s);
    base = convex_decomposition(mesh, axis);
  }
  state.counters["triangles"] = static_cast<double>(mesh.num_triangles());
  state.counters["pieces"] = static_cast<double>(cd.pieces.size());
  state.counters["err_pct"] = 100 * cd.volume_error;
  state.counters["s"] = cd.time_s;
  state.counters["axis_pieces"] = static_cast<double>(base.pieces.size());
  state.counters["axis_err_pct"] = 100 * base.volume_error;
  state.counters["axis_s"] = base.time_s;
  state.counters["s_ratio"] = cd.time_s / base.time_s;
  if (cd.budget_exhausted) state.SetLabel("budget exhausted");
}

void cgal(benchmark::State& state, const char* name) {
  decompose(state, kData / "objects/cgal" / (std::string(name) + ".off"), LengthUnit::kMetre, 0.06);
}

void BM_Bracket(benchmark::State& s) {
  decompose(s, kSource / "data/objects/bracket.stl", LengthUnit::kMillimetre);
}
void BM_Anchor(benchmark::State& s) { cgal(s, "anchor"); }
void BM_Couplingdown(benchmark::State& s) { cgal(s, "couplingdown"); }
void BM_Rotor(benchmark::State& s) { cgal(s, "rotor"); }
void BM_Pinion(benchmark::State& s) { cgal(s, "pinion"); }
void BM_Joint(benchmark::State& s) { cgal(s, "joint"); }
void BM_Spool(benchmark::State& s) { cgal(s, "spool"); }
void BM_Benchy(benchmark::State& s) {
  decompose(s, kData / "objects/benchy/3DBenchy.3mf", LengthUnit::kMillimetre);
}

#define PICKPLAN_CONVEX_BENCH(f) \
  BENCHMARK(f)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime()
PICKPLAN_CONVEX_BENCH(BM_Bracket);
PICKPLAN_CONVEX_BENCH(BM_Anchor);
PICKPLAN_CONVEX_BENCH(BM_Couplingdown);
PICKPLAN_CONVEX_BENCH(BM_Rotor);
PICKPLAN_CONVEX_BENCH(BM_Pinion);
PICKPLAN_CONVEX_BENCH(BM_Joint);
PICKPLAN_CONVEX_BENCH(BM_Spool);
PICKPLAN_CONVEX_BENCH(BM_Benchy);

}  // namespace

BENCHMARK_MAIN();
