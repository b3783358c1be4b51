// The grasp database used by several `pickplan` processes at once, in read-only folders, and
// damaged: the real CLI run concurrently from threads.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <barrier>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "pickplan/core/rng.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "grasp_records.hpp"
#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using db::Vec3;
using nlohmann::json;

const fs::path kBracket = fs::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool has_sidecars(const fs::path& p) {
  return fs::exists(p.string() + "-wal") || fs::exists(p.string() + "-shm");
}

// A shipped hand's name: `grasps export` loads the hand again (its mount and link names).
db::HandRecord hand_record() {
  db::HandRecord h;
  h.name = "franka_hand";
  h.file_hash = db::sha256_hex("jaw");
  h.file_path = "franka_hand.yaml";
  h.joint_names = {"left", "right"};
  return h;
}

db::ObjectRecord box_record() {
  return db::make_object_record(geometry::make_box(Vec3(0.05, 0.03, 0.02)), "box", "box.stl", "mm");
}

/// A run of `n` grasps (candidates 0..n-1) written through the library; returns the run id.
std::int64_t write_run(const fs::path& p, std::uint64_t seed, int n) {
  auto d = db::GraspDatabase::open(p, db::OpenMode::kCreate);
  const auto run =
      d.begin_run({d.upsert_object(box_record()), d.upsert_hand(hand_record()), "p", "{}", seed})
          .run.id;
  Rng rng(seed);
  for (int i = 0; i < n; ++i) d.add_grasp(run, random_jaw_grasp(rng, i, true));
  d.finish_run(run, {});
  return run;
}

std::string plan_cmd(const fs::path& db, std::uint64_t seed, int n = 6) {
  return "grasps plan " + quote(kBracket) + " --hand franka_hand --planner antipodal --n " +
         std::to_string(n) + " --budget 20 --seed " + std::to_string(seed) + " --db " + quote(db) +
         " --json";
}

/// Collects failures from many threads; the test reports the first few.
struct Failures {
  std::mutex m;
  std::vector<std::string> list;
  void add(const std::string& s) {
    std::lock_guard lock(m);
    list.push_back(s);
  }
  std::string first() {
    std::lock_guard lock(m);
    std::string out;
    for (std::size_t i = 0; i < list.size() && i < 5; ++i) out += list[i] + "\n---\n";
    return out;
  }
  bool empty() {
    std::lock_guard lock(m);
    return list.empty();
  }
};

// Two identical plans started at the same moment on a database that does not exist yet: both
// exit 0, the file holds one run with each grasp once.
TEST(CliGraspsConcurrency, TwoIdenticalPlansAtOnceOnANewFile) {
  ScopedTempDir d;
  for (int round = 0; round < 4; ++round) {
    SCOPED_TRACE(round);
    const auto db = d.path / ("same" + std::to_string(round) + ".db");
    std::barrier start(2);
    CommandResult r[2];
    std::thread t0([&] {
      start.arrive_and_wait();
      r[0] = run_cli(plan_cmd(db, 11));
    });
    std::thread t1([&] {
      start.arrive_and_wait();
      r[1] = run_cli(plan_cmd(db, 11));
    });
    t0.join();
    t1.join();
    for (const auto& x : r) ASSERT_EQ(x.exit_code, 0) << x.err << x.out;
    const auto a = json::parse(r[0].out), b = json::parse(r[1].out);
    EXPECT_EQ(a["run_id"], b["run_id"]);
    auto dbh = db::GraspDatabase::open(db, db::OpenMode::kReadOnly);
    const auto runs = dbh.runs();
    ASSERT_EQ(runs.size(), 1u);
    EXPECT_NE(runs[0].status, "running");
    std::set<int> candidates;
    for (const auto& g : dbh.query_grasps({})) {
      EXPECT_TRUE(candidates.insert(g.grasp.candidate_index).second) << "stored twice";
    }
    EXPECT_EQ(static_cast<long>(candidates.size()), a["distinct_fc"].get<long>());
    EXPECT_EQ(dbh.integrity_check(), "ok");
  }
  // Two different plans creating a new file at once: two runs.
  const auto db = d.path / "two.db";
  std::barrier start(2);
  CommandResult r[2];
  std::thread t0([&] {
    start.arrive_and_wait();
    r[0] = run_cli(plan_cmd(db, 1));
  });
  std::thread t1([&] {
    start.arrive_and_wait();
    r[1] = run_cli(plan_cmd(db, 2));
  });
  t0.join();
  t1.join();
  for (const auto& x : r) ASSERT_EQ(x.exit_code, 0) << x.err;
  EXPECT_EQ(db::GraspDatabase::open(db, db::OpenMode::kReadOnly).runs().size(), 2u);
}

// list/show/export while a writer commits grasps in another process: never "locked".
TEST(CliGraspsConcurrency, ReadersWhileAWriterPlans) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  const auto first = write_run(db, 1, 3);
  std::atomic<bool> done{false};
  Failures failures;
  std::thread writer([&] {
    for (std::uint64_t seed = 100; seed < 104; ++seed) {
      const auto r = run_cli(plan_cmd(db, seed, 20));
      if (r.exit_code != 0) failures.add("plan exit " + std::to_string(r.exit_code) + ": " + r.err);
    }
    done = true;
  });
  std::vector<std::thread> readers;
  std::atomic<int> reads{0};
  for (int t = 0; t < 3; ++t) {
    readers.emplace_back([&, t] {
      const std::string cmds[3] = {"grasps list --json --db " + quote(db),
                                   "grasps show 1 --json --db " + quote(db),
                                   "grasps export --format json --db " + quote(db)};
      for (int i = 0; !done; ++i) {
        const auto r = run_cli(cmds[(i + t) % 3]);
        if (r.exit_code != 0)
          failures.add(cmds[(i + t) % 3] + " exit " + std::to_string(r.exit_code) + ": " + r.err);
        ++reads;
      }
    });
  }
  writer.join();
  for (auto& t : readers) t.join();
  EXPECT_TRUE(failures.empty()) << failures.first();
  EXPECT_GT(reads.load(), 3);
  EXPECT_EQ(first, 1);
  EXPECT_FALSE(has_sidecars(db)) << "the last connection to close removes -wal/-shm";
}

// The acceptance test: 4 writers and 4 readers on one database (PICKPLAN_DB_STRESS_S seconds,
// default 30). Writers 0 and 1 run `grasps plan` (the same seeds, so identical plans race);
// writers 2 and 3 write runs through the library, opening and closing the file for each.
// Readers run `grasps list/show/export` and library queries. No error may surface, every
// grasp must be stored exactly once, and the file must pass integrity_check.
TEST(CliGraspsConcurrency, FourWritersFourReaders) {
  double seconds = 30;
  if (const char* s = std::getenv("PICKPLAN_DB_STRESS_S"); s != nullptr && *s != '\0') {
    seconds = std::atof(s);
  }
  ScopedTempDir d;
  const auto db = d.path / "stress.db";
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(seconds * 1e3));
  const auto running = [&] { return std::chrono::steady_clock::now() < deadline; };
  Failures failures;
  std::mutex m;
  std::map<std::uint64_t, int> library_runs;  // seed -> grasps written
  std::map<std::uint64_t, long> cli_runs;     // seed -> distinct_fc reported (max)
  std::atomic<long> committed{0};             // grasps known to be committed
  std::atomic<bool> created{false};
  std::vector<std::thread> threads;
  for (int w = 0; w < 2; ++w) {
    threads.emplace_back([&] {
      for (std::uint64_t i = 0; running(); ++i) {
        const std::uint64_t seed = 1000 + i;  // both writers walk the same seeds
        const auto r = run_cli(plan_cmd(db, seed, 4));
        if (r.exit_code != 0) {
          failures.add("plan seed " + std::to_string(seed) + " exit " +
                       std::to_string(r.exit_code) + ": " + r.err);
          continue;
        }
        created = true;
        std::lock_guard lock(m);
        auto& n = cli_runs[seed];
        n = std::max(n, json::parse(r.out)["distinct_fc"].get<long>());
      }
    });
  }
  for (int w = 2; w < 4; ++w) {
    threads.emplace_back([&, w] {
      for (std::uint64_t i = 0; running(); ++i) {
        const std::uint64_t seed = 100000 * static_cast<std::uint64_t>(w) + i;
        const int n = 3 + static_cast<int>(i % 5);
        try {
          write_run(db, seed, n);
          created = true;
          committed += n;
          std::lock_guard lock(m);
          library_runs[seed] = n;
        } catch (const std::exception& e) {
          failures.add("library writer seed " + std::to_string(seed) + ": " + e.what());
        }
      }
    });
  }
  std::atomic<long> reads{0};
  for (int r = 0; r < 4; ++r) {
    threads.emplace_back([&, r] {
      while (!created && running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      long last = 0;
      for (int i = 0; running(); ++i) {
        if (r < 2) {
          const std::string cmd = (i % 3 == 0   ? "grasps list --json --limit 5 --db "
                                   : i % 3 == 1 ? "grasps show 1 --json --db "
                                                : "grasps export --format json --limit 5 --db ") +
                                  quote(db);
          const auto res = run_cli(cmd);
          // 1: no grasp stored yet (the first writers are still planning).
          const bool ok = res.exit_code == 0 || (res.exit_code == 1 && committed == 0) ||
                          (res.exit_code == 2 && i % 3 == 1 && committed == 0 &&
                           res.err.find("no such id") != std::string::npos);
          if (!ok) failures.add(cmd + " exit " + std::to_string(res.exit_code) + ": " + res.err);
        } else {
          try {
            auto h = db::GraspDatabase::open(db, db::OpenMode::kReadOnly);
            const long before = committed;
            const long n = h.count_grasps();
            if (n < last || n < before) {
              failures.add("reader saw " + std::to_string(n) + " grasps after " +
                           std::to_string(std::max(last, before)));
            }
            last = n;
            for (const auto& g : h.query_grasps({.limit = 10})) {
              if (!h.get_grasp(g.grasp.id)) failures.add("listed grasp vanished");
            }
          } catch (const std::exception& e) {
            failures.add(std::string("library reader: ") + e.what());
          }
        }
        ++reads;
      }
    });
  }
  for (auto& t : threads) t.join();
  ASSERT_TRUE(failures.empty()) << failures.list.size() << " failures:\n" << failures.first();
  // Every grasp stored exactly once, every run finished.
  auto h = db::GraspDatabase::open(db, db::OpenMode::kReadOnly);
  EXPECT_EQ(h.integrity_check(), "ok");
  std::map<std::uint64_t, db::PlannerRun> by_seed;
  for (const auto& run : h.runs()) {
    EXPECT_NE(run.status, "running") << "run " << run.id;
    EXPECT_TRUE(by_seed.emplace(run.seed, run).second) << "two runs for seed " << run.seed;
  }
  long expected = 0;
  for (const auto& [seed, n] : library_runs) {
    ASSERT_TRUE(by_seed.contains(seed)) << "library run lost, seed " << seed;
    EXPECT_EQ(by_seed[seed].grasp_count, n) << "seed " << seed;
    expected += n;
  }
  for (const auto& [seed, n] : cli_runs) {
    ASSERT_TRUE(by_seed.contains(seed)) << "planned run lost, seed " << seed;
    EXPECT_GE(by_seed[seed].grasp_count, n) << "seed " << seed;
    expected += by_seed[seed].grasp_count;
  }
  EXPECT_EQ(by_seed.size(), library_runs.size() + cli_runs.size());
  const auto all = h.query_grasps({});
  EXPECT_EQ(static_cast<long>(all.size()), expected);
  std::set<std::pair<std::int64_t, int>> keys;
  for (const auto& g : all) {
    EXPECT_TRUE(keys.insert({g.run_id, g.grasp.candidate_index}).second)
        << "grasp stored twice: run " << g.run_id << " candidate " << g.grasp.candidate_index;
  }
  EXPECT_GE(library_runs.size(), 4u);
  EXPECT_GE(cli_runs.size(), 2u);
  EXPECT_GT(reads.load(), 8);
  std::printf("[ stress   ] %.0f s: %zu library runs, %zu planned runs, %zu grasps, %ld reads\n",
              seconds, library_runs.size(), cli_runs.size(), all.size(), reads.load());
}

/// Runs the CLI as a user who may not write the test's folder: `nobody` when the tests run as
/// root (root writes anywhere), else the current user after the folder is made read-only.
struct ReadOnlyFolder {
  fs::path dir;
  std::string prefix;
  bool usable = true;
  explicit ReadOnlyFolder(const fs::path& d) : dir(d) {
    if (::geteuid() == 0) {
      usable = std::system("setpriv --version >/dev/null 2>&1") == 0;
      prefix = "setpriv --reuid=65534 --regid=65534 --clear-groups";
    } else {
      fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                               fs::perms::group_exec | fs::perms::others_read |
                               fs::perms::others_exec);
    }
  }
  ~ReadOnlyFolder() {
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
  }
};

// A database in a folder the user cannot write: list, show and export work and create nothing
// beside it; writing is refused with exit 2.
TEST(CliGraspsReadOnly, ReadOnlyFolderAllowsReads) {
  ScopedTempDir d;
  const auto dir = d.path / "ro";
  fs::create_directories(dir);
  const auto db = dir / "g.db";
  write_run(db, 1, 4);
  ASSERT_FALSE(has_sidecars(db));
  ::chmod(d.path.c_str(), 0755);
  ReadOnlyFolder ro(dir);
  if (!ro.usable) GTEST_SKIP() << "running as root without setpriv: cannot drop to nobody";
  const auto before = slurp(db);
  auto r = run_cli("grasps list --json --db " + quote(db), ro.prefix);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["count"], 4);
  r = run_cli("grasps show 1 --json --db " + quote(db), ro.prefix);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("grasps export --format json --db " + quote(db), ro.prefix);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["count"], 4);
  EXPECT_FALSE(has_sidecars(db));
  // Writing there: bad environment, exit 2 (not an internal error), nothing changed.
  r = run_cli(plan_cmd(db, 5), ro.prefix);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_cli("grasps export --format json --db " + quote(db) + " --out " + quote(dir / "x.json"),
              ro.prefix);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(slurp(db), before);
  EXPECT_FALSE(has_sidecars(db));
  // With -wal/-shm already there (another user's writer is open or crashed) reads still work.
  {
    sqlite3* c = nullptr;
    ASSERT_EQ(sqlite3_open_v2(db.c_str(), &c, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(c, "SELECT COUNT(*) FROM grasps", nullptr, nullptr, nullptr), SQLITE_OK);
    ASSERT_TRUE(has_sidecars(db));
    r = run_cli("grasps list --json --db " + quote(db), ro.prefix);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    sqlite3_close(c);
  }
}

// Databases that read commands refuse (another application's, a newer schema) get no -wal or
// -shm files beside them, and stay byte-identical.
TEST(CliGraspsConcurrency, RefusedDatabasesLeaveNoWalOrShm) {
  ScopedTempDir d;
  const auto foreign = d.path / "foreign.db";
  const auto newer = d.path / "newer.db";
  {
    sqlite3* c = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &c), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(c, "PRAGMA journal_mode=WAL; CREATE TABLE invoices(id INTEGER)", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(c);
  }
  write_run(newer, 1, 2);
  {
    sqlite3* c = nullptr;
    ASSERT_EQ(sqlite3_open(newer.c_str(), &c), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(c, "INSERT INTO schema_version VALUES(99, 'later', 'future')", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(c);
  }
  for (const auto& [file, msg] : std::vector<std::pair<fs::path, std::string>>{
           {foreign, "another application's SQLite database"}, {newer, "newer than this"}}) {
    ASSERT_FALSE(has_sidecars(file));
    const std::string before = slurp(file);
    const std::vector<std::string> cmds = {
        "grasps list --json --db ", "grasps show 1 --db ", "grasps export --format json --db ",
        "grasps plan " + quote(kBracket) + " --hand franka_hand --planner antipodal --n 2 --db "};
    for (const auto& cmd : cmds) {
      const auto r = run_cli(cmd + quote(file));
      EXPECT_EQ(r.exit_code, 2) << cmd << file;
      EXPECT_NE(r.err.find(msg), std::string::npos) << r.err;
      EXPECT_FALSE(has_sidecars(file)) << cmd << file;
    }
    EXPECT_EQ(slurp(file), before) << file;
  }
}

// A database with one damaged page (integrity_check fails) that planning would not read:
// `grasps plan --db` refuses it with exit 2 before writing, the file byte-identical.
TEST(CliGraspsPlan, DamagedDatabaseRefusedUntouched) {
  ScopedTempDir d;
  const auto db = d.path / "g.db";
  auto r = run_cli(plan_cmd(db, 3, 8));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(has_sidecars(db));
  std::int64_t page = -1;
  {
    sqlite3* c = nullptr;
    ASSERT_EQ(sqlite3_open_v2(("file:" + db.string() + "?immutable=1").c_str(), &c,
                              SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr),
              SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(c, "SELECT rootpage FROM sqlite_schema WHERE name='objects_name'",
                                 -1, &s, nullptr),
              SQLITE_OK);
    ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
    page = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    sqlite3_close(c);
  }
  std::string bytes = slurp(db);
  ASSERT_GT(page, 1);
  ASSERT_LE(static_cast<std::size_t>(page) * 4096, bytes.size());
  Rng rng(5);
  for (std::size_t i = static_cast<std::size_t>(page - 1) * 4096;
       i < static_cast<std::size_t>(page) * 4096; ++i) {
    bytes[i] = static_cast<char>(rng.uniform_int(256));
  }
  std::ofstream(db, std::ios::binary | std::ios::trunc) << bytes;
  {
    sqlite3* c = nullptr;
    ASSERT_EQ(sqlite3_open_v2(("file:" + db.string() + "?immutable=1").c_str(), &c,
                              SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr),
              SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(c, "PRAGMA integrity_check", -1, &s, nullptr), SQLITE_OK);
    const int rc = sqlite3_step(s);
    const std::string first =
        rc == SQLITE_ROW ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) : "error";
    sqlite3_finalize(s);
    sqlite3_close(c);
    ASSERT_NE(first, "ok") << "the damage must be real";
  }
  for (const std::uint64_t seed : {3, 4}) {  // the finished run again, and a new run
    r = run_cli(plan_cmd(db, seed, 8));
    EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("corrupt"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("quick_check"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(db.string()), std::string::npos) << r.err;
    EXPECT_EQ(slurp(db), bytes) << "the damaged database was written";
    EXPECT_FALSE(has_sidecars(db));
  }
}

}  // namespace
}  // namespace pickplan::testing
