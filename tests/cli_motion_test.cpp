// `pickplan plan` and `pickplan bench motion` end to end on the shipped Panda and its demo
// table scene (data/scenes): solved paths and trajectories, every failure status with its exit
// code and message, determinism, the benchmark's JSON and its OMPL log read back by
// ompl_benchmark_statistics.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


std::string robot_args() { return panda_args(); }
std::string demo_args() {
  return robot_args() + " --scene " + quote(kSrc / "data/scenes/panda_table.yaml") +
         " --request " + quote(kSrc / "data/scenes/panda_table_request.yaml");
}

// The demo request with its start or goal joint values replaced.
fs::path request_with(const fs::path& dir, const std::string& from, const std::string& to) {
  std::ifstream in(kSrc / "data/scenes/panda_table_request.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const fs::path p = dir / "request.yaml";
  std::ofstream(p) << text;
  return p;
}

TEST(CliPlan, DemoSolvedWithTrajectory) {
  ScopedTempDir d;
  const auto traj = d.path / "traj.json";
  const auto r = run_cli("plan " + demo_args() + " --json --seed 4 --trajectory-out " + quote(traj));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_EQ(j["seed"], 4);
  EXPECT_EQ(j["planner"], "rrtc");
  ASSERT_GE(j["path"].size(), 2u);
  EXPECT_LE(j["simplified_length"].get<double>(), j["path_length"].get<double>() + 1e-12);
  const auto& t = j["trajectory"];
  EXPECT_EQ(t["joint_names"].size(), 8u);  // 7 arm joints + the finger (mimic excluded)
  ASSERT_GE(t["points"].size(), 2u);
  // The finger is not in group "arm": it stays at its start value.
  for (const auto& p : t["points"]) EXPECT_EQ(p["positions"][7], 0.04);
  for (const char* k : {"load_s", "setup_s", "plan_s", "simplify_s", "time_parameterize_s",
                        "total_s"})
    EXPECT_TRUE(j["timing"].contains(k)) << k;
  std::ifstream f(traj);
  const auto tj = json::parse(f);
  EXPECT_EQ(tj["points"].size(), t["points"].size());
}

TEST(CliPlan, SameSeedSameOutputApartFromTimings) {
  const auto strip = [](json j) {
    j.erase("timing");
    return j;
  };
  const auto a = run_cli("plan " + demo_args() + " --json --seed 9");
  const auto b = run_cli("plan " + demo_args() + " --json --seed 9");
  ASSERT_EQ(a.exit_code, 0);
  ASSERT_EQ(b.exit_code, 0);
  EXPECT_EQ(strip(json::parse(a.out)), strip(json::parse(b.out)));
}

TEST(CliPlan, OmplPlannerOnTheSameProblem) {
  const auto r = run_cli("plan " + demo_args() + " --json --planner ompl:RRTConnect");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["planner"], "ompl:RRTConnect");
}

TEST(CliPlan, BadInputGetsAStatusAMessageAndExit2) {
  ScopedTempDir d;
  // Start inside the crate (the hand lowered onto it), goal outside the limits, a joint the
  // robot lacks, an unknown planner, a zero budget.
  const auto in_crate =
      request_with(d.path, "position: [-0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04]",
                   "position: [0.0, 0.6, 0.0, -1.6, 0.0, 2.3, 0.785, 0.04]");
  auto r = run_cli("plan " + robot_args() + " --scene " +
                   quote(kSrc / "data/scenes/panda_table.yaml") + " --request " + quote(in_crate) +
                   " --json");
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(json::parse(r.out)["status"], "invalid_start");
  EXPECT_NE(r.err.find("touches"), std::string::npos) << r.err;

  const auto beyond = request_with(d.path, "{joint_name: panda_joint4, position: -2.0}",
                                   "{joint_name: panda_joint4, position: 0.5}");
  r = run_cli("plan " + demo_args().substr(0, demo_args().find(" --request")) + " --request " +
              quote(beyond) + " --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(json::parse(r.out)["status"], "invalid_goal");
  EXPECT_NE(r.err.find("outside its limits"), std::string::npos) << r.err;

  const auto unknown = request_with(d.path, "{joint_name: panda_joint4,", "{joint_name: elbow,");
  r = run_cli("plan " + demo_args().substr(0, demo_args().find(" --request")) + " --request " +
              quote(unknown));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("elbow"), std::string::npos) << r.err;

  r = run_cli("plan " + demo_args() + " --planner rrt-fast");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("valid: rrtc"), std::string::npos) << r.err;

  r = run_cli("plan " + demo_args() + " --budget -1");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(CliPlan, TinyBudgetIsATimeoutWithExit1) {
  // 1 ms for the whole command: loading the robot alone takes longer.
  const auto r = run_cli("plan " + demo_args() + " --budget 0.001 --json");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["status"], "timeout");
  EXPECT_NE(j["message"].get<std::string>().find("budget"), std::string::npos);
}

// A problem folder in the MBM layout made from the demo: the benchmark's JSON keys, and its
// OMPL log read by ompl_benchmark_statistics into the database Planner Arena opens.
TEST(CliBenchMotion, DemoFolderJsonAndOmplLog) {
  ScopedTempDir d;
  const fs::path dir = d.path / "problems" / "table_panda";
  fs::create_directories(dir);
  for (const char* id : {"0001", "0002"}) {
    fs::copy_file(kSrc / "data/scenes/panda_table.yaml", dir / ("scene" + std::string(id) + ".yaml"));
    fs::copy_file(kSrc / "data/scenes/panda_table_request.yaml",
                  dir / ("request" + std::string(id) + ".yaml"));
  }
  const auto log = d.path / "bench.log";
  const auto r = run_cli("bench motion " + robot_args() + " --problems " + quote(d.path) +
                         " --baseline ompl --json --per-problem --verify 0.004 --log " + quote(log));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  for (const auto* run : {&j, &j["baseline"]})
    for (const char* k : {"problems", "solved", "success_rate", "median_planning_time_s",
                          "p95_planning_time_s", "median_simplify_time_s",
                          "median_path_length_before", "median_path_length_after"}) {
      EXPECT_TRUE((*run)["overall"].contains(k)) << k;
      EXPECT_TRUE((*run)["scenes"]["table"].contains(k)) << k;
    }
  EXPECT_EQ(j["overall"]["solved"], 2);
  EXPECT_EQ(j["overall"]["verify_failures"], 0);
  EXPECT_EQ(j["baseline"]["overall"]["solved"], 2);
  EXPECT_GT(j["speedup_median"].get<double>(), 0);
  EXPECT_EQ(j["problems"].size(), 2u);
  ASSERT_TRUE(fs::exists(log));
  const auto db = d.path / "bench.db";
  const std::string cmd = "cd " + quote(d.path) + " && ompl_benchmark_statistics " + quote(log) +
                          " -d " + quote(db) + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "ompl_benchmark_statistics rejected the log";
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT COUNT(*), SUM(solved) FROM runs", -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 4);  // 2 problems × 2 planners
  EXPECT_EQ(sqlite3_column_int(st, 1), 4);
  sqlite3_finalize(st);
  sqlite3_close(h);
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

// --seed -1 and 2^64 are refused by every command with a seed (not wrapped to 2^64-1).
TEST(CliSeeds, NegativeOrTooLargeSeedsAreBadInput) {
  const std::string urdf = quote(kSrc / "data/robots/panda/panda.urdf");
  for (const char* seed : {"-1", "18446744073709551616", "1.5"}) {
    for (const std::string& cmd :
         {"plan " + demo_args() + " --seed " + seed, "robot acm " + urdf + " --seed " + seed,
          "grasps plan " + quote(kSrc / "data/objects/bracket.stl") +
              " --hand franka_hand --planner medial --seed " + seed,
          "bench motion " + robot_args() + " --problems . --seed " + seed}) {
      const auto r = run_cli(cmd);
      EXPECT_EQ(r.exit_code, 2) << cmd;
      EXPECT_NE(r.err.find("0 ... 2^64-1"), std::string::npos) << cmd << ": " << r.err;
    }
  }
  EXPECT_EQ(run_cli("plan " + demo_args() + " --seed 18446744073709551615").exit_code, 0);
}

}  // namespace
}  // namespace pickplan::testing
