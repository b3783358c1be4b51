// `pickplan pick` end to end on the shipped Panda-on-a-table scenario: a verified pick with its
// plan file, exit codes for bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kScenario = fs::path(PICKPLAN_SOURCE_DIR) / "data/scenarios/panda_table_pick.yaml";

TEST(CliPick, ShippedScenarioIsPickedAndVerified) {
  ScopedTempDir d;
  const auto plan = d.path / "plan.json";
  const auto r = run_cli("pick " + quote(kScenario) + " --json --seed 2 --out " + quote(plan));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["part"], "bracket");
  EXPECT_TRUE(j["simulation"]["success"].get<bool>());
  EXPECT_GT(j["simulation"]["rise_m"].get<double>(), 0.08);
  EXPECT_GE(j["grasp"]["rank"].get<int>(), 1);
  for (const char* k : {"load_s", "grasp_s", "ik_s", "motion_s", "sim_s", "total_s"}) {
    EXPECT_TRUE(j["timing"].contains(k)) << k;
  }
  const auto full = json::parse(std::ifstream(plan));
  EXPECT_GT(full["approach"]["points"].size(), 2u);
  EXPECT_EQ(full["approach"]["joint_names"].size(), full["approach"]["points"][0]["positions"].size());
  EXPECT_GT(full["lift"]["points"].size(), 1u);
}

TEST(CliPick, BadInputExitsTwo) {
  auto r = run_cli("pick /no/such/scenario.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no such scenario"), std::string::npos) << r.err;
  r = run_cli("pick " + quote(kScenario) + " --object gear");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bracket"), std::string::npos) << r.err;
  r = run_cli("pick " + quote(kScenario) + " --budget 0");
  EXPECT_EQ(r.exit_code, 2);
  for (const char* bad : {"nan", "inf", "-1", "1s"}) {
    r = run_cli("pick " + quote(kScenario) + " --budget " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("seconds"), std::string::npos) << r.err;
    r = run_cli("bench pick " + quote(kScenario) + " --check-budget " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
  }
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

TEST(CliBenchPick, FrontCellsPrintEspAndErt) {
  const auto fdm = fs::path(PICKPLAN_SOURCE_DIR) / "data/scenarios/fdm_unloading.yaml";
  const auto r = run_cli("bench pick " + quote(fdm) + " --runs 1 --position front --json");
  ASSERT_NE(r.exit_code, 2) << r.err;
  const auto j = json::parse(r.out);
  ASSERT_EQ(j["cells"].size(), 2u);
  for (const auto& c : j["cells"]) {
    for (const char* k : {"object", "position", "gripper", "feasible", "reason", "runs",
                          "successes", "esp", "ert_s", "rotated", "mean_time"}) {
      EXPECT_TRUE(c.contains(k)) << k;
    }
    EXPECT_EQ(c["position"], "front");
    EXPECT_EQ(c["runs"], 1);
  }
  const auto text = run_cli("bench pick " + quote(fdm) + " --runs 1 --position front --gripper youbot_gripper");
  EXPECT_NE(text.out.find("ESP"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("ERT"), std::string::npos);
  EXPECT_EQ(run_cli("bench pick " + quote(fdm) + " --position behind").exit_code, 2);
}

TEST(CliBenchPick, PartOutOfReachIsInfeasibleByTheExhaustiveCheck) {
  ScopedTempDir d;
  const auto scenario = far_pick_scenario(d.path);
  const auto r = run_cli("bench pick " + quote(scenario) +
                         " --runs 1 --budget 3 --check-grasps 5 --json");
  ASSERT_EQ(r.exit_code, 1) << r.err;
  const auto j = json::parse(r.out);
  ASSERT_EQ(j["cells"].size(), 1u);
  const auto& c = j["cells"][0];
  EXPECT_EQ(c["successes"], 0);
  EXPECT_EQ(c["feasible"], false) << c.dump(2);
  ASSERT_TRUE(c.contains("feasibility_check"));
  EXPECT_EQ(c["feasibility_check"]["result"], "infeasible");
  EXPECT_EQ(c["feasibility_check"]["reachable"], 0);
  EXPECT_GT(c["feasibility_check"]["grasps"].get<int>(), 0);
  const auto plain = run_cli("bench pick " + quote(scenario) + " --runs 1 --budget 3 --check-grasps 5");
  EXPECT_NE(plain.out.find("infeasible"), std::string::npos) << plain.out;
}

}  // namespace
}  // namespace pickplan::testing
