// Per-configuration cost of forward kinematics + a full collision check (self +
// environment) of the Panda in MotionBenchMaker scenes: FCL (meshes) against the sphere
// checker (generated conservative model, and the 59-sphere spherized URDF), measured in the
// same run, ratio printed. Data: ../shared/data (robots/panda, motion/mbm).
// Diagnostics (environment variables): PICKPLAN_BENCH_OVERSHOOT=fine,piece,coarse (m) sets the
// generated cover; PICKPLAN_BENCH_NOTABLES skips the pair tables; PICKPLAN_BENCH_NOSELF /
// PICKPLAN_BENCH_NOENV check only the environment / only self collision in the sphere
// checkers; PICKPLAN_BENCH_NO5 allows the wrist pairs link5–{link7, hand, fingers};
// PICKPLAN_BENCH_SERIAL=k sets SphereCheckerSettings::serial_lanes (0: lane-parallel only),
// PICKPLAN_BENCH_GRID=h its grid_cell (0: no obstacle grid).
#include <benchmark/benchmark.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"

namespace {

using namespace pickplan;
using namespace pickplan::collision;

const std::filesystem::path kData = PICKPLAN_SHARED_DATA;
const char* kScenes[] = {"table_pick",     "table_under_pick", "box", "bookshelf_small",
                         "bookshelf_tall", "bookshelf_thin",   "cage"};
constexpr int kPool = 4096;  // random configurations per scene (seed 1)
constexpr int kFclPerIter = 64;
constexpr double kEdge = 0.5;  // rad: joint-space length of a motion in pools[1]

struct World {
  robot::RobotModel model;
  AllowedCollisionMatrix acm;
  RobotBodies links;
  SphereModel generated, spherized;
  std::vector<Scene> scenes;
  // pools[0]: kPool random configurations; pools[1]: kPool/8 motions (a random start, a
  // straight segment of kEdge rad in a random joint-space direction, kept within the limits)
  // of 8 evenly spaced configurations each, one motion per kernel batch (the edge checks of a
  // sampling-based planner).
  std::vector<double> pools[2];                           // kPool × 7 each
  std::vector<std::vector<std::uint8_t>> fcl_verdict[2];  // per pool, per scene, per config
  std::filesystem::path tmp;
  ~World() {
    std::error_code ec;
    std::filesystem::remove_all(tmp, ec);
  }
};

World& world() {
  static World w = [] {
    World x;
    x.model = robot::load_urdf(kData / "robots/panda/panda.urdf");
    std::vector<std::pair<std::string, std::string>> pairs;
    tinyxml2::XMLDocument doc;
    doc.LoadFile((kData / "robots/panda/panda.srdf").c_str());
    for (auto* e = doc.RootElement()->FirstChildElement("disable_collisions"); e;
         e = e->NextSiblingElement("disable_collisions"))
      pairs.emplace_back(e->Attribute("link1"), e->Attribute("link2"));
    if (std::getenv("PICKPLAN_BENCH_NO5"))
      for (const char* o : {"panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger"})
        pairs.emplace_back("panda_link5", o);
    x.acm = AllowedCollisionMatrix::from_names(x.model, pairs);
    x.links = make_robot_bodies(x.model, x.acm);
    SphereCoverSettings cover;  // PICKPLAN_BENCH_COVER=R,E overrides max_radius, max_edge
    if (const char* e = std::getenv("PICKPLAN_BENCH_COVER"))
      std::sscanf(e, "%lf,%lf", &cover.max_radius, &cover.max_edge);
    if (const char* e = std::getenv("PICKPLAN_BENCH_OVERSHOOT"))
      std::sscanf(e, "%lf,%lf,%lf", &cover.max_overshoot, &cover.piece_edge,
                  &cover.coarse_overshoot);
    const auto t0 = std::chrono::steady_clock::now();
    x.generated =
        generate_sphere_model(x.model, x.links, cover, !std::getenv("PICKPLAN_BENCH_NOTABLES"));
    std::printf("sphere model generated in %.2f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::printf("generated model: %zu spheres + %zu coarse (max_overshoot %g m, piece_edge %g m)\n",
                x.generated.num_spheres(), x.generated.num_coarse_spheres(), cover.max_overshoot,
                cover.piece_edge);
    for (const auto& t : x.generated.pair_tables)
      std::printf(
          "  pair table %s-%s: %zu joints, %.1f%% of cells certified apart, %zu evaluations\n",
          x.model.links[t.link_a].name.c_str(), x.model.links[t.link_b].name.c_str(), t.q.size(),
          100 * t.certified, t.evaluations);
    x.spherized = load_sphere_model(kData / "robots/panda/panda_spherized.urdf", x.model);
    x.tmp = std::filesystem::temp_directory_path() /
            ("pickplan-bench-collision-" + std::to_string(::getpid()));
    std::filesystem::create_directories(x.tmp);
    std::string files;
    for (const char* s : kScenes) files += std::string(" problems/") + s + "_panda/scene0001.yaml";
    const std::string cmd = "tar -xjf '" + (kData / "motion/mbm/panda_problems.tar.bz2").string() +
                            "' -C '" + x.tmp.string() + "'" + files;
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "cannot extract MBM scenes\n");
    for (const char* s : kScenes)
      x.scenes.push_back(
          load_planning_scene(x.tmp / "problems" / (std::string(s) + "_panda") / "scene0001.yaml"));
    Rng rng(1);
    for (int i = 0; i < kPool; ++i) {
      const auto q = robot::random_configuration(x.model, rng);
      x.pools[0].insert(x.pools[0].end(), q.begin(), q.end());
    }
    for (int e = 0; e < kPool / 8; ++e) {
      const auto a = robot::random_configuration(x.model, rng);
      Eigen::VectorXd dir(7);
      for (int j = 0; j < 7; ++j) dir[j] = rng.uniform(-1, 1);
      dir *= kEdge / dir.norm();
      for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 7; ++j) {
          const auto& J = x.model.joints[x.model.q_joints[j]];
          x.pools[1].push_back(std::clamp(a[j] + dir[j] * k / 7.0, J.lower, J.upper));
        }
    }
    for (int p = 0; p < 2; ++p)
      for (const Scene& sc : x.scenes) {
        FclChecker c(x.model, x.links, sc);
        std::vector<std::uint8_t> v(kPool);
        for (int i = 0; i < kPool; ++i)
          v[i] = c.in_collision(std::span<const double>(x.pools[p].data() + 7 * i, 7));
        x.fcl_verdict[p].push_back(std::move(v));
      }
    return x;
  }();
  return w;
}

// Keys: (method, scene · 2 + pool).
std::map<std::pair<std::string, int>, double> g_ns;     // ns per configuration
std::map<int, double> g_coll;                           // fraction colliding (FCL)
std::map<std::pair<std::string, int>, double> g_false;  // FCL-free flagged colliding, fraction
std::map<std::pair<std::string, int>, long> g_missed;   // FCL-colliding reported free

void BM_Fcl(benchmark::State& st) {
  World& w = world();
  const int s = static_cast<int>(st.range(0)), p = static_cast<int>(st.range(1));
  FclChecker c(w.model, w.links, w.scenes[s]);
  int i = 0, hits = 0, calls = 0;
  for (auto _ : st) {
    for (int k = 0; k < kFclPerIter; ++k, i = (i + 1) % kPool, ++calls)
      hits += c.in_collision(std::span<const double>(w.pools[p].data() + 7 * i, 7));
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * kFclPerIter);
  g_coll[2 * s + p] = static_cast<double>(hits) / calls;
}

void sphere_batch(benchmark::State& st, const SphereModel& model, bool avx2, const char* key) {
  World& w = world();
  const int s = static_cast<int>(st.range(0)), p = static_cast<int>(st.range(1));
  SphereCheckerSettings set;
  set.use_avx2 = avx2;
  if (std::getenv("PICKPLAN_BENCH_NOSELF")) set.checks.self_collision = false;
  if (std::getenv("PICKPLAN_BENCH_NOENV")) set.checks.environment = false;
  if (const char* e = std::getenv("PICKPLAN_BENCH_SERIAL")) set.serial_lanes = std::atoi(e);
  if (const char* e = std::getenv("PICKPLAN_BENCH_GRID")) set.grid_cell = std::atof(e);
  SphereChecker c(w.model, model, w.scenes[s], w.acm, set);
  std::vector<std::uint8_t> out(kPool);
  double fastest = 1e30;  // the fastest pass over the pool: robust to other load
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    c.in_collision_batch(w.pools[p], out);
    benchmark::DoNotOptimize(out.data());
    fastest = std::min(
        fastest,
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
  }
  st.counters["min_ns"] = fastest / kPool;  // per configuration, fastest pass
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * kPool);
  st.SetLabel(std::string(c.kernel()));
  long free = 0, flagged = 0, missed = 0;
  for (int i = 0; i < kPool; ++i) {
    const bool f = w.fcl_verdict[p][s][i];
    free += !f;
    flagged += !f && out[i];
    missed += f && !out[i];
  }
  g_false[{key, 2 * s + p}] = free ? static_cast<double>(flagged) / free : 0;
  g_missed[{key, 2 * s + p}] = missed;
}

void BM_SphereBatch(benchmark::State& st) {
  sphere_batch(st, world().generated, true, "generated");
}
void BM_SphereBatchGeneric(benchmark::State& st) {
  sphere_batch(st, world().generated, false, "generic");
}
void BM_SpherizedBatch(benchmark::State& st) {
  sphere_batch(st, world().spherized, true, "spherized");
}

void BM_SphereSingle(benchmark::State& st) {
  World& w = world();
  const int s = static_cast<int>(st.range(0));
  SphereChecker c(w.model, w.generated, w.scenes[s], w.acm);
  int i = 0;
  for (auto _ : st) {
    for (int k = 0; k < 256; ++k, i = (i + 1) % kPool)
      benchmark::DoNotOptimize(
          c.in_collision(std::span<const double>(w.pools[0].data() + 7 * i, 7)));
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * 256);
}

void scenes_pools(benchmark::internal::Benchmark* b) {
  for (int p = 0; p < 2; ++p)
    for (int s = 0; s < 7; ++s) b->Args({s, p});
}
void scenes(benchmark::internal::Benchmark* b) {
  for (int s = 0; s < 7; ++s) b->Args({s, 0});
}
BENCHMARK(BM_Fcl)->Apply(scenes_pools)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SphereBatch)->Apply(scenes_pools)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SphereBatchGeneric)->Apply(scenes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SpherizedBatch)->Apply(scenes_pools)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SphereSingle)->Apply(scenes)->Unit(benchmark::kMicrosecond);

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const std::string name = r.benchmark_name();
      const auto slash = name.find('/');
      const std::string fn = name.substr(0, slash);
      const auto slash2 = name.find('/', slash + 1);
      const int s = 2 * std::stoi(name.substr(slash + 1)) + std::stoi(name.substr(slash2 + 1));
      const double per_iter = fn == "BM_Fcl" ? kFclPerIter : fn == "BM_SphereSingle" ? 256 : kPool;
      g_ns[{fn, s}] = r.GetAdjustedCPUTime() * 1e3 / per_iter;  // CPU µs per iteration → ns
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (!std::filesystem::exists(kData / "robots/panda/panda.urdf") ||
      !std::filesystem::exists(kData / "motion/mbm/panda_problems.tar.bz2")) {
    std::fprintf(stderr,
                 "bench_collision: needs the shared data (robots/panda, motion/mbm) at %s; "
                 "nothing measured\n",
                 kData.c_str());
    return 2;
  }
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  for (int p = 0; p < 2; ++p) {
    if (p == 0)
      std::printf(
          "\nPanda FK + self + environment check per configuration (ns), %d random "
          "configurations (seed 1), MBM scene0001 of each scene\n",
          kPool);
    else
      std::printf(
          "\nThe same on %d motions of %g rad, 8 evenly spaced configurations each (one "
          "motion per 8-lane batch)\n",
          kPool / 8, kEdge);
    std::printf("%-17s %6s %9s %9s %7s %7s %6s %9s %11s %9s %8s\n", "scene", "coll%", "FCL",
                "spheres", "ratio", "false%", "missed", "sse2", "spherized", "false%", "single");
    for (int s = 0; s < 7; ++s) {
      const int k = 2 * s + p;
      const double f = g_ns[{"BM_Fcl", k}], b = g_ns[{"BM_SphereBatch", k}];
      if (f == 0 || b == 0) continue;
      std::printf("%-17s %5.1f%% %9.0f %9.1f %6.0fx %6.1f%% %6ld %9.1f %11.1f %8.1f%% %8.1f\n",
                  kScenes[s], 100 * g_coll[k], f, b, f / b, 100 * g_false[{"generated", k}],
                  g_missed[{"generated", k}], g_ns[{"BM_SphereBatchGeneric", k}],
                  g_ns[{"BM_SpherizedBatch", k}], 100 * g_false[{"spherized", k}],
                  g_ns[{"BM_SphereSingle", k}]);
    }
  }
  std::printf(
      "false%%: FCL-free configurations the sphere model reports colliding; missed: FCL-colliding "
      "configurations it reports free (must be 0 for the generated, conservative model)\n");
  benchmark::Shutdown();
  return 0;
}
