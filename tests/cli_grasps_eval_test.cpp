// Planned and evaluated scores agree: `grasps plan` stores the ε that `grasp eval` gives for the
// same pose (one default scoring), and `grasps eval --id` re-scores a stored grasp to it.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kBracket = quote(kSrc / "data/objects/bracket.stl");

json run_json(const std::string& args) {
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  try {
    return json::parse(r.out);
  } catch (const json::exception&) {
    ADD_FAILURE() << args << ": stdout is not JSON:\n" << r.out;
    return json::object();
  }
}

std::string pose_flag(const json& pose) {
  const auto& p = pose["position"];
  const auto& q = pose["orientation"];
  char buf[256];
  std::snprintf(buf, sizeof buf, "'%.17g %.17g %.17g %.17g %.17g %.17g %.17g'",
                p["x"].get<double>(), p["y"].get<double>(), p["z"].get<double>(),
                q["x"].get<double>(), q["y"].get<double>(), q["z"].get<double>(),
                q["w"].get<double>());
  return buf;
}

// Plans into a database, then checks every stored grasp against `grasps eval --id` (exactly)
// and `grasp eval --pose` (the pose as printed, so to rounding).
void expect_plan_and_eval_agree(const std::string& hand, const std::string& planner) {
  ScopedTempDir d;
  const std::string db = quote(d.path / "g.db");
  const auto plan = run_json("grasps plan " + kBracket + " --hand " + hand + " --planner " +
                             planner + " --n 4 --seed 3 --json --db " + db);
  ASSERT_GT(plan["distinct_fc"].get<int>(), 0);
  const auto list = run_json("grasps list --json --db " + db);
  ASSERT_EQ(list["count"], plan["distinct_fc"]);
  for (const auto& row : list["grasps"]) {
    const std::string id = std::to_string(row["id"].get<long long>());
    const auto stored = run_json("grasps show " + id + " --json --db " + db);
    const double eps = stored["epsilon"].get<double>();
    const auto re = run_json("grasps eval --id " + id + " --json --db " + db);
    EXPECT_EQ(re["epsilon"].get<double>(), eps) << hand << " grasp " << id;
    EXPECT_EQ(re["contacts"].size(), stored["contacts"].size()) << hand << " grasp " << id;
    EXPECT_TRUE(re["force_closure"].get<bool>()) << hand << " grasp " << id;
    EXPECT_EQ(re["stored"]["epsilon"].get<double>(), eps);
    EXPECT_EQ(re["pose"], stored["pose"]);
    const auto ev =
        run_json("grasp eval " + kBracket + " --hand " + hand + " --preshape " +
                 stored["preshape"].get<std::string>() + " --pose " + pose_flag(stored["pose"]) +
                 (re["approach"].get<bool>() ? " --approach" : "") + " --json");
    EXPECT_NEAR(ev["epsilon"].get<double>(), eps, 1e-9 + 1e-6 * eps) << hand << " grasp " << id;
    EXPECT_EQ(ev["contacts"].size(), stored["contacts"].size()) << hand << " grasp " << id;
  }
}

TEST(CliGraspsEval, PlannedEpsilonIsEvalsEpsilonParallelJaw) {
  expect_plan_and_eval_agree("franka_hand", "antipodal");
}

TEST(CliGraspsEval, PlannedEpsilonIsEvalsEpsilonArticulatedHand) {
  expect_plan_and_eval_agree("barrett_bh8", "surface-normal");
}

TEST(CliGraspsEval, BadInputExitsTwo) {
  ScopedTempDir d;
  const std::string db = quote(d.path / "g.db");
  run_json("grasps plan " + kBracket +
           " --hand franka_hand --planner antipodal --n 1 --seed 1 --json --db " + db);
  auto r = run_cli("grasps eval --id 999 --db " + db);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("grasp 999: no such id"), std::string::npos) << r.err;
  ASSERT_EQ(
      run_cli("mesh generate sphere " + quote(d.path / "ball.obj") + " --radius 0.03").exit_code,
      0);
  r = run_cli("grasps eval --id 1 --db " + db + " --mesh " + quote(d.path / "ball.obj"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is not the object 'bracket'"), std::string::npos) << r.err;
  r = run_cli("grasps eval --id 0 --db " + db);
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace pickplan::testing
