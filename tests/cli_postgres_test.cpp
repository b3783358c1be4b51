// The grasp database on a PostgreSQL server (a real one, started by the test on loopback):
// the same grasps as a SQLite file, 4 shards and 4 library writers at once without loss,
// duplicates or "locked", merges in and out, an unreachable server or another application's
// tables refused with exit 2 and a clear message.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <mutex>
#include <thread>

#include "db_build_support.hpp"
#include "grasp_records.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "postgres_server.hpp"
#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// `grasps list --json`, `show` and `export` give the same grasps from a SQLite file and from
// PostgreSQL, bit for bit (apart from the database's name); `db merge` copies either way.
TEST(Postgres, SameGraspsAsASqliteFileAndMergesBothWays) {
  PostgresServer pg;
  PICKPLAN_REQUIRE_POSTGRES(pg);
  ASSERT_TRUE(pg.createdb("grasps"));
  ScopedTempDir d;
  const auto file = d.path / "g.db";
  const auto url = pg.url("grasps");
  const std::string bracket = quote(kSrc / "data/objects/bracket.stl");
  for (const auto& db : {file.string(), url}) {
    for (const char* planner : {"antipodal", "medial-grid"}) {
      const auto r = run_cli("grasps plan " + bracket + " --hand franka_hand --planner " + planner +
                             " --n 15 --seed 4 --db '" + db + "' --json");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(json::parse(r.out)["run_state"], "new");
    }
  }
  const auto listed = [](const std::string& db) {
    const auto r = run_cli("grasps list --json --db '" + db + "'");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    auto j = json::parse(r.out);
    j.erase("db");
    return j;
  };
  const json from_file = listed(file.string());
  EXPECT_EQ(from_file["count"], 30);
  EXPECT_EQ(listed(url), from_file);
  // A planned run is found again, not planned twice.
  auto r = run_cli("grasps plan " + bracket +
                   " --hand franka_hand --planner antipodal --n 15 --seed 4 --json --db " + url);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["run_state"], "finished");
  for (const char* cmd : {"grasps show 7 --json", "grasps export --format json"}) {
    const auto a = run_cli(std::string(cmd) + " --db " + quote(file));
    const auto b = run_cli(std::string(cmd) + " --db " + url);
    ASSERT_EQ(a.exit_code, 0) << a.err;
    ASSERT_EQ(b.exit_code, 0) << b.err;
    auto ja = json::parse(a.out), jb = json::parse(b.out);
    for (auto* j : {&ja, &jb}) {
      j->erase("db");
      if (j->contains("run_info")) {  // show: the run's times differ
        for (const char* k : {"started_at", "finished_at", "time_s", "timings"})
          (*j)["run_info"].erase(k);
      }
    }
    EXPECT_EQ(ja, jb) << cmd;
  }
  // PostgreSQL into a new file, the file into a second PostgreSQL database.
  r = run_cli("db merge " + url + " -o " + quote(d.path / "copy.db") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(listed((d.path / "copy.db").string()), from_file);
  ASSERT_TRUE(pg.createdb("second"));
  r = run_cli("db merge " + quote(file) + " -o " + pg.url("second") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(listed(pg.url("second")), from_file);
  // A password in the URL never reaches the output.
  const std::string with_password =
      "postgresql://pickplan:s3cret@127.0.0.1:" + std::to_string(pg.port()) + "/grasps";
  r = run_cli("grasps plan " + bracket +
              " --hand franka_hand --planner antipodal --n 15 --seed 4 --json --db " + with_password);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["db"], "postgresql://pickplan:***@127.0.0.1:" +
                                          std::to_string(pg.port()) + "/grasps");
  for (const std::string& cmd : {"grasps list --json --db " + with_password,
                                 "db merge " + with_password + " -o " + quote(d.path / "c2.db") +
                                     " --json",
                                 "db merge " + with_password + " -o " + quote(d.path / "c3.db")}) {
    r = run_cli(cmd);
    ASSERT_EQ(r.exit_code, 0) << cmd << ": " << r.err;
    EXPECT_EQ(r.out.find("s3cret"), std::string::npos) << cmd << ": " << r.out;
    if (cmd.find("--json") != std::string::npos) {  // the JSON names the database
      EXPECT_NE(r.out.find("pickplan:***@"), std::string::npos) << cmd << ": " << r.out;
    }
  }
  r = run_cli("db merge " + url + " -o " + url);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("both an input and the output"), std::string::npos) << r.err;
}

// Four shards of one manifest at once into one PostgreSQL database equal a one-process build
// into a SQLite file, and no shard sees a lock error.
TEST(Postgres, FourShardsAtOnceEqualOneProcess) {
  PostgresServer pg;
  PICKPLAN_REQUIRE_POSTGRES(pg);
  ASSERT_TRUE(pg.createdb("shared"));
  ScopedTempDir d;
  const auto manifest = write_manifest(d.path);
  const auto one = d.path / "one.db";
  (void)run_cli(build(manifest, one));
  const auto url = pg.url("shared");
  std::vector<std::string> shards;
  for (int i = 0; i < 4; ++i) {
    shards.push_back(cli(build(manifest, url, " --shard " + std::to_string(i) + "/4")));
  }
  for (const auto& r : run_parallel(shards)) {
    EXPECT_LE(r.exit_code, 1) << r.err;  // 1: the shard with the missing file
    EXPECT_EQ(r.err.find("locked"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("busy"), std::string::npos) << r.err;
  }
  EXPECT_EQ(grasps_by_object(url), grasps_by_object(one));
  // Run again: every object is found complete, nothing is added.
  const auto again = run_shell(cli(build(manifest, url, " --json")));
  EXPECT_EQ(again.exit_code, 1) << again.err;  // the missing file
  EXPECT_EQ(grasps_by_object(url), grasps_by_object(one));
}

// A build into PostgreSQL killed with SIGKILL mid-object resumes without loss or duplicates.
TEST(Postgres, AKilledShardResumesWithoutLossOrDuplicates) {
  PostgresServer pg;
  PICKPLAN_REQUIRE_POSTGRES(pg);
  ASSERT_TRUE(pg.createdb("cut"));
  ScopedTempDir d;
  expect_a_killed_build_resumes(d.path, pg.url("cut"));
}

// Four library writers (each its own connection, identical runs racing) and four readers on
// one database: every grasp stored exactly once, values bit-identical to what was written.
TEST(Postgres, FourWritersFourReadersLoseAndDuplicateNothing) {
  PostgresServer pg;
  PICKPLAN_REQUIRE_POSTGRES(pg);
  ASSERT_TRUE(pg.createdb("stress"));
  const auto url = pg.url("stress");
  db::ObjectRecord object;
  object.hash = std::string(64, 'a');
  object.name = "part";
  object.source_path = "part.stl";
  object.triangles = 12;
  db::HandRecord hand;
  hand.name = "franka_hand";
  hand.file_hash = std::string(64, 'b');
  hand.joint_names = {"finger_joint1", "finger_joint2"};
  // The grasps every writer of seed s stores: the same for writers that share a seed.
  const auto grasps_of = [](std::uint64_t seed) {
    Rng rng(seed);
    std::vector<grasp::Grasp> gs;
    for (int i = 0; i < 25; ++i) gs.push_back(random_jaw_grasp(rng, i));
    gs[0].roll = -0.0;                        // sign of zero kept
    gs[1].quality.epsilon = std::nan("");     // not computed: NULL, sorted last
    gs[2].pose.translation().x() = 1e-310;    // subnormal
    return gs;
  };
  std::atomic<bool> done{false};
  std::atomic<int> errors{0}, reads{0};
  std::string first_error;
  std::mutex m;
  const auto note = [&](const std::exception& e) {
    std::lock_guard lock(m);
    if (errors++ == 0) first_error = e.what();
  };
  std::vector<std::thread> threads;
  for (int w = 0; w < 4; ++w) {
    threads.emplace_back([&, w] {
      try {
        for (std::uint64_t round = 0; round < 4; ++round) {
          auto database = db::GraspDatabase::open(url, db::OpenMode::kCreate);
          const auto object_id = database.upsert_object(object);
          const auto hand_id = database.upsert_hand(hand);
          const std::uint64_t seed = round * 2 + static_cast<std::uint64_t>(w % 2);
          auto run = database.begin_run({object_id, hand_id, "antipodal", "{}", seed});
          if (run.state == db::RunState::kFinished) continue;
          for (const auto& g : grasps_of(seed)) database.add_grasp(run.run.id, g);
          db::RunSummary summary;
          summary.candidates = 25;
          database.finish_run(run.run.id, summary);
        }
      } catch (const std::exception& e) {
        note(e);
      }
    });
  }
  for (int r = 0; r < 4; ++r) {
    threads.emplace_back([&] {
      while (!done) {
        try {
          auto database = db::GraspDatabase::open(url, db::OpenMode::kReadOnly);
          (void)database.query_grasps({});
          ++reads;
        } catch (const InputError& e) {
          // Before the first writer created the tables there is nothing to read yet.
          if (std::string(e.what()).find("no pickplan grasp database") == std::string::npos)
            note(e);
        } catch (const std::exception& e) {
          note(e);
        }
      }
    });
  }
  for (int w = 0; w < 4; ++w) threads[w].join();
  done = true;
  for (std::size_t t = 4; t < threads.size(); ++t) threads[t].join();
  EXPECT_EQ(errors.load(), 0) << first_error;
  EXPECT_GT(reads.load(), 0);
  const auto database = db::GraspDatabase::open(url, db::OpenMode::kReadOnly);
  EXPECT_TRUE(database.is_postgres());
  EXPECT_EQ(database.integrity_check(), "ok");
  ASSERT_EQ(database.runs().size(), 8u);
  EXPECT_EQ(database.count_grasps(), 8 * 25);
  for (const auto& run : database.runs()) {
    EXPECT_EQ(run.status, "ok");
    const auto expected = grasps_of(run.seed);
    auto stored = database.query_grasps({.run_id = run.id});
    ASSERT_EQ(stored.size(), expected.size());
    std::sort(stored.begin(), stored.end(), [](const auto& a, const auto& b) {
      return a.grasp.candidate_index < b.grasp.candidate_index;
    });
    for (std::size_t i = 0; i < stored.size(); ++i) {
      const auto& g = stored[i].grasp;
      const auto& e = expected[i];
      EXPECT_EQ(g.pose.matrix(), e.pose.matrix());
      EXPECT_EQ(std::signbit(g.roll), std::signbit(e.roll));
      EXPECT_EQ(g.roll, e.roll);
      EXPECT_EQ(g.final_q, e.final_q);
      if (std::isnan(e.quality.epsilon)) {
        EXPECT_TRUE(std::isnan(g.quality.epsilon));
      } else {
        EXPECT_EQ(g.quality.epsilon, e.quality.epsilon);
      }
      ASSERT_EQ(g.contacts.size(), e.contacts.size());
      EXPECT_EQ(g.contacts[1].point, e.contacts[1].point);
    }
    // Best first, NULL ε after every number.
    const auto best = database.query_grasps({.run_id = run.id, .force_closure_only = true});
    for (std::size_t i = 1; i < best.size(); ++i) {
      const double a = best[i - 1].grasp.quality.epsilon, b = best[i].grasp.quality.epsilon;
      EXPECT_TRUE(std::isnan(b) || a >= b) << i;
    }
  }
}

// Starting the program and loading what it loads before it connects, several times slower
// under the sanitizers.
#if defined(__SANITIZE_ADDRESS__)
constexpr double kStartSlack = 2.5;
#else
constexpr double kStartSlack = 0.0;
#endif

// A server that refuses, and one that accepts the connection but never answers: exit 2 within
// 5 s, naming the URL without its password. Another application's tables: exit 2, untouched.
TEST(Postgres, UnreachableServerAndForeignTablesAreClearErrors) {
  // Nothing listens on a port just found free.
  const int closed_port = free_loopback_port();
  // A listener that never accepts: the kernel completes the handshake, nothing answers.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t n = sizeof sa;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0);
  ASSERT_EQ(::listen(fd, 8), 0);
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &n), 0);
  const int silent_port = ntohs(sa.sin_port);
  for (const int port : {closed_port, silent_port}) {
    const std::string url =
        "postgresql://pickplan:s3cret@127.0.0.1:" + std::to_string(port) + "/grasps";
    for (const std::string& cmd :
         {"grasps list --db " + url,
          "grasps plan " + quote(kSrc / "data/objects/bracket.stl") +
              " --hand franka_hand --planner antipodal --n 3 --db " + url}) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = run_cli(cmd);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
      EXPECT_LT(s, 5.0 + kStartSlack) << cmd;
      EXPECT_NE(r.err.find("cannot connect to the PostgreSQL server"), std::string::npos) << r.err;
      EXPECT_EQ(r.err.find("s3cret"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("pickplan:***@127.0.0.1"), std::string::npos) << r.err;
    }
  }
  ::close(fd);

  PostgresServer pg;
  PICKPLAN_REQUIRE_POSTGRES(pg);
  ASSERT_TRUE(pg.createdb("other"));
  ASSERT_EQ(pg.psql("other", "CREATE TABLE objects(x integer); INSERT INTO objects VALUES (7)")
                .exit_code,
            0);
  auto r = run_cli("grasps plan " + quote(kSrc / "data/objects/bracket.stl") +
                   " --hand franka_hand --planner antipodal --n 3 --db " + pg.url("other"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("of another application"), std::string::npos) << r.err;
  EXPECT_EQ(pg.psql("other", "SELECT string_agg(table_name, ',') FROM information_schema.tables "
                             "WHERE table_schema = 'public'")
                .out,
            "objects\n");
  EXPECT_EQ(pg.psql("other", "SELECT x FROM objects").out, "7\n");
  // A database without pickplan's tables: reading says how to create them; a missing database
  // says how to create it.
  ASSERT_TRUE(pg.createdb("empty"));
  r = run_cli("grasps list --db " + pg.url("empty"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("create one by planning with --db"), std::string::npos) << r.err;
  r = run_cli("grasps list --db " + pg.url("nosuch"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("createdb"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pickplan::testing
