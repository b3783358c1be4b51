// Grasp database: grasps inserted per second (one transaction each, with synchronous NORMAL
// and FULL, and batched) and query times on a 10k-grasp database, in one run.
//   ./build/release/bench/bench_db
// The file lives in $TMPDIR (default /tmp); the disk and the page cache dominate the
// one-per-transaction figures.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "pickplan/core/rng.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/geometry/primitives.hpp"

namespace {

using namespace pickplan;
namespace fs = std::filesystem;
using geometry::Vec3;

std::map<std::string, double> g_rate;  // benchmark -> grasps per second

fs::path temp_db(const std::string& tag) {
  const auto p = fs::temp_directory_path() /
                 ("pickplan-bench-db-" + std::to_string(::getpid()) + "-" + tag + ".db");
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(p.string() + s);
  return p;
}

void remove_db(const fs::path& p) {
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(p.string() + s);
}

// A planner-like grasp: 2-jaw hand, 2-4 contacts, quality set.
grasp::Grasp make_grasp(Rng& rng, int index) {
  grasp::Grasp g;
  g.grasp_type = "precision_pinch";
  g.start_point = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.05;
  g.approach = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
  g.roll = rng.uniform(-M_PI, M_PI);
  g.preshape = "open";
  g.preshape_q = {0.04, 0.04};
  g.final_q = {rng.uniform(0, 0.04), rng.uniform(0, 0.04)};
  const Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  g.pose.linear() = q.normalized().toRotationMatrix();
  g.pose.translation() = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.1;
  for (int i = 0; i < 2 + static_cast<int>(rng.uniform_int(3)); ++i) {
    hand::HandContact c;
    c.point = Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.02;
    c.normal = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
    c.link = 1 + i % 2;
    c.finger = i % 2;
    g.contacts.push_back(c);
  }
  g.quality.force_closure = rng.uniform() < 0.7;
  g.quality.epsilon = g.quality.force_closure ? rng.uniform(0, 0.3) : 0.0;
  g.quality.volume = g.quality.force_closure ? rng.uniform(0, 1e-6) : 0.0;
  g.candidate_index = index;
  return g;
}

struct Fixture {
  fs::path path;
  db::GraspDatabase db;
  std::int64_t object = -1, hand = -1;
  Fixture(const std::string& tag, db::Synchronous sync)
      : path(temp_db(tag)),
        db(db::GraspDatabase::open(path, db::OpenMode::kCreate, db::OpenSettings{sync, 5000})) {
    object = db.upsert_object(
        db::make_object_record(geometry::make_box(Vec3(0.05, 0.03, 0.02)), "box", "", "m"));
    db::HandRecord h;
    h.name = "jaw";
    h.file_hash = db::sha256_hex("jaw");
    h.joint_names = {"left", "right"};
    hand = db.upsert_hand(h);
  }
  ~Fixture() { remove_db(path); }
};

void insert_bench(benchmark::State& st, db::Synchronous sync, const std::string& name) {
  const int batch = static_cast<int>(st.range(0));
  Fixture f(name + std::to_string(batch), sync);
  Rng rng(1);
  std::uint64_t seed = 0;
  std::int64_t run = f.db.begin_run({f.object, f.hand, "bench", "{}", seed}).run.id;
  std::vector<grasp::Grasp> gs;
  for (int i = 0; i < batch; ++i) gs.push_back(make_grasp(rng, i));
  int next = 0;
  std::int64_t inserted = 0;
  for (auto _ : st) {
    if (next + batch > 100000) {  // fresh run, keep indices unique
      run = f.db.begin_run({f.object, f.hand, "bench", "{}", ++seed}).run.id;
      next = 0;
    }
    for (auto& g : gs) g.candidate_index = next++;
    if (batch == 1) {
      benchmark::DoNotOptimize(f.db.add_grasp(run, gs[0]));
    } else {
      benchmark::DoNotOptimize(f.db.add_grasps(run, gs));
    }
    inserted += batch;
  }
  st.SetItemsProcessed(inserted);
  st.counters["grasps_per_s"] =
      benchmark::Counter(static_cast<double>(inserted), benchmark::Counter::kIsRate);
}

void BM_InsertOnePerTx_Normal(benchmark::State& st) {
  insert_bench(st, db::Synchronous::kNormal, "normal");
}
void BM_InsertOnePerTx_Full(benchmark::State& st) {
  insert_bench(st, db::Synchronous::kFull, "full");
}
void BM_InsertBatched_Normal(benchmark::State& st) {
  insert_bench(st, db::Synchronous::kNormal, "batch");
}

// 10k grasps: 4 objects × 2 hands × 2 planners × 625 grasps.
Fixture& query_fixture() {
  static Fixture* f = [] {
    auto* x = new Fixture("query", db::Synchronous::kNormal);
    std::vector<std::int64_t> objects = {x->object};
    for (int i = 1; i < 4; ++i) {
      objects.push_back(x->db.upsert_object(
          db::make_object_record(geometry::make_box(Vec3(0.05 + 0.01 * i, 0.03, 0.02)),
                                 "box" + std::to_string(i), "", "m")));
    }
    db::HandRecord h2;
    h2.name = "robotiq";
    h2.file_hash = db::sha256_hex("robotiq");
    h2.joint_names = {"finger"};
    const std::int64_t hands[2] = {x->hand, x->db.upsert_hand(h2)};
    Rng rng(2);
    for (const auto o : objects) {
      for (const auto h : hands) {
        for (const char* p : {"surface-normal", "medial-grid"}) {
          const auto run = x->db.begin_run({o, h, p, "{}", 1}).run.id;
          std::vector<grasp::Grasp> gs;
          for (int i = 0; i < 625; ++i) gs.push_back(make_grasp(rng, i));
          x->db.add_grasps(run, gs);
        }
      }
    }
    return x;
  }();
  return *f;
}

void BM_QueryObjectAll(benchmark::State& st) {  // 2500 grasps of one object, best first
  auto& f = query_fixture();
  std::size_t n = 0;
  for (auto _ : st) n = f.db.query_grasps({.object = "box2"}).size();
  st.counters["grasps"] = static_cast<double>(n);
  st.counters["total"] = static_cast<double>(f.db.count_grasps());
}

void BM_QueryTop10(benchmark::State& st) {  // best 10 force-closure grasps, object + hand
  auto& f = query_fixture();
  std::size_t n = 0;
  for (auto _ : st) {
    n = f.db.query_grasps(
                {.object = "box1", .hand = "robotiq", .force_closure_only = true, .limit = 10})
            .size();
  }
  st.counters["grasps"] = static_cast<double>(n);
}

void BM_QueryAll10k(benchmark::State& st) {
  auto& f = query_fixture();
  std::size_t n = 0;
  for (auto _ : st) n = f.db.query_grasps({}).size();
  st.counters["grasps"] = static_cast<double>(n);
}

void BM_GetById(benchmark::State& st) {
  auto& f = query_fixture();
  Rng rng(3);
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.db.get_grasp(1 + static_cast<std::int64_t>(rng.uniform_int(10000))));
  }
}

BENCHMARK(BM_InsertOnePerTx_Normal)->Arg(1)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_InsertOnePerTx_Full)->Arg(1)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_InsertBatched_Normal)
    ->Arg(100)
    ->Arg(1000)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_QueryObjectAll)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QueryTop10)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_QueryAll10k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GetById)->Unit(benchmark::kMicrosecond);

// Collects grasps_per_s per run for the summary table.
class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const auto it = r.counters.find("grasps_per_s");
      if (it != r.counters.end()) g_rate[r.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  Reporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();
  const auto base = g_rate.find("BM_InsertOnePerTx_Normal/1/real_time");
  if (base != g_rate.end() && base->second > 0) {
    const double one = base->second;
    std::printf("\n%-40s %14s %12s\n", "insert mode (wall clock)", "grasps/s", "vs 1/tx");
    for (const auto& [name, rate] : g_rate) {
      std::printf("%-40s %14.0f %11.2fx\n", name.c_str(), rate, rate / one);
    }
  }
  return 0;
}
