// Ray casting and proximity query throughput on a YCB mesh (single thread).
//
//   build/<dir>/bench/bench_queries --benchmark_counters_tabular=true
//
// items_per_second is rays (or query points) per second on one core.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/raycaster.hpp"

namespace {

using pickplan::Rng;
using pickplan::geometry::MeshBvh;
using pickplan::geometry::Ray;
using pickplan::geometry::RayCaster;
using pickplan::geometry::RayHit;
using pickplan::geometry::Tri;
using pickplan::geometry::TriangleMesh;
using pickplan::geometry::Vec3;

constexpr const char* kMeshPath =
    PICKPLAN_SHARED_DATA "/objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj";
constexpr int kBatch = 1024;
constexpr int kPool = 64 * kBatch;  // distinct rays / points, cycled through

// Minimal OBJ reader (v and f lines, polygons fanned) so the bench depends only on the mesh.
TriangleMesh read_obj(const char* path) {
  std::ifstream in(path);
  if (!in) return {};
  std::vector<Vec3> v;
  std::vector<Tri> t;
  std::string line;
  std::vector<std::uint32_t> idx;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[1] != ' ') continue;
    std::istringstream ls(line.substr(2));
    if (line[0] == 'v') {
      double x = 0, y = 0, z = 0;
      ls >> x >> y >> z;
      v.emplace_back(x, y, z);
    } else if (line[0] == 'f') {
      idx.clear();
      std::string tok;
      while (ls >> tok) {
        const long i = std::stol(tok.substr(0, tok.find('/')));
        idx.push_back(static_cast<std::uint32_t>(i > 0 ? i - 1 : static_cast<long>(v.size()) + i));
      }
      for (std::size_t k = 2; k < idx.size(); ++k) t.push_back({idx[0], idx[k - 1], idx[k]});
    }
  }
  return TriangleMesh(std::move(v), std::move(t));
}

Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double n = v.norm();
    if (n > 1e-3 && n <= 1) return v / n;
  }
}

struct Scene {
  TriangleMesh mesh;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<MeshBvh> bvh;
  std::vector<Ray> rays;     // from a sphere around the object towards points in its box
  std::vector<Vec3> points;  // near the object: its box grown by 10% of the diagonal

  Scene() : mesh(read_obj(kMeshPath)) {
    if (mesh.empty()) return;
    caster = std::make_unique<RayCaster>(mesh);
    bvh = std::make_unique<MeshBvh>(mesh);
    std::fprintf(stderr,
                 "mesh: %zu triangles, %zu vertices; RayCaster build %.1f ms (packets of %d), "
                 "MeshBvh build %.1f ms (%zu nodes, depth %d)\n",
                 mesh.num_triangles(), mesh.num_vertices(), 1e3 * caster->build_seconds(),
                 caster->packet_width(), 1e3 * bvh->build_seconds(), bvh->num_nodes(),
                 bvh->depth());
    Rng rng(12345);
    const auto& b = mesh.bounds();
    const Vec3 c = b.center();
    const double radius = b.diagonal();
    auto in_box = [&](double margin) {
      const Vec3 lo = b.min - Vec3::Constant(margin), hi = b.max + Vec3::Constant(margin);
      return Vec3(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()),
                  rng.uniform(lo.z(), hi.z()));
    };
    rays.resize(kPool);
    for (Ray& r : rays) {
      r.origin = c + radius * random_unit(rng);
      r.dir = (in_box(0.0) - r.origin).normalized();
    }
    points.resize(kPool);
    for (Vec3& p : points) p = in_box(0.1 * radius);
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

bool ready(benchmark::State& state) {
  if (scene().mesh.empty()) {
    state.SkipWithError((std::string("cannot read ") + kMeshPath).c_str());
    return false;
  }
  return true;
}

void BM_RayIntersectSingle(benchmark::State& state) {
  if (!ready(state)) return;
  const Scene& s = scene();
  std::size_t i = 0, hits = 0, n = 0;
  for (auto _ : state) {
    for (int k = 0; k < kBatch; ++k) {
      const RayHit h = s.caster->intersect(s.rays[i]);
      benchmark::DoNotOptimize(h);
      hits += h.hit;
      i = (i + 1) % s.rays.size();
    }
    n += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
  state.counters["hit_fraction"] = static_cast<double>(hits) / static_cast<double>(n);
}
BENCHMARK(BM_RayIntersectSingle);

void BM_RayIntersectBatch(benchmark::State& state) {
  if (!ready(state)) return;
  const Scene& s = scene();
  std::vector<RayHit> out(kBatch);
  std::size_t base = 0, hits = 0, n = 0;
  for (auto _ : state) {
    s.caster->intersect(std::span<const Ray>(s.rays).subspan(base, kBatch), out);
    benchmark::DoNotOptimize(out.data());
    for (const RayHit& h : out) hits += h.hit;
    base = (base + kBatch) % s.rays.size();
    n += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
  state.counters["hit_fraction"] = static_cast<double>(hits) / static_cast<double>(n);
  state.counters["packet_width"] = s.caster->packet_width();
}
BENCHMARK(BM_RayIntersectBatch);

void BM_RayOccluded(benchmark::State& state) {
  if (!ready(state)) return;
  const Scene& s = scene();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    for (int k = 0; k < kBatch; ++k) {
      benchmark::DoNotOptimize(s.caster->occluded(s.rays[i]));
      i = (i + 1) % s.rays.size();
    }
    n += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
}
BENCHMARK(BM_RayOccluded);

void BM_RayCountCrossings(benchmark::State& state) {
  if (!ready(state)) return;
  const Scene& s = scene();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    for (int k = 0; k < kBatch; ++k) {
      benchmark::DoNotOptimize(s.caster->count_crossings(s.rays[i]));
      i = (i + 1) % s.rays.size();
    }
    n += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
}
BENCHMARK(BM_RayCountCrossings);

void BM_ClosestPoint(benchmark::State& state) {
  if (!ready(state)) return;
  const Scene& s = scene();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    for (int k = 0; k < kBatch; ++k) {
      benchmark::DoNotOptimize(s.bvh->closest_point(s.points[i]));
      i = (i + 1) % s.points.size();
    }
    n += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
}
BENCHMARK(BM_ClosestPoint);

void BM_SignedDistance(benchmark::State& state) {
  if (!ready(state)) return;
  const Scene& s = scene();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    for (int k = 0; k < kBatch; ++k) {
      benchmark::DoNotOptimize(s.bvh->signed_distance(s.points[i]));
      i = (i + 1) % s.points.size();
    }
    n += kBatch;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n));
}
BENCHMARK(BM_SignedDistance);

void BM_BuildRayCaster(benchmark::State& state) {
  if (!ready(state)) return;
  for (auto _ : state) {
    RayCaster rc(scene().mesh);
    benchmark::DoNotOptimize(&rc);
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(scene().mesh.num_triangles()));
}
BENCHMARK(BM_BuildRayCaster)->Unit(benchmark::kMillisecond);

void BM_BuildMeshBvh(benchmark::State& state) {
  if (!ready(state)) return;
  for (auto _ : state) {
    MeshBvh bvh(scene().mesh);
    benchmark::DoNotOptimize(&bvh);
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(scene().mesh.num_triangles()));
}
BENCHMARK(BM_BuildMeshBvh)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
