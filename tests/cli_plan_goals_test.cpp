// `pickplan plan` with pose goals: a grasp set from `pickplan grasps plan --json` (IK-RRT and
// RRT-Connect), and MoveIt position + orientation goal constraints, on the shipped Panda and
// its demo table scene. Every solved path ends where the reached goal puts the hand.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


std::string robot_args() {
  return panda_args() + " --scene " + quote(kSrc / "data/scenes/panda_table.yaml");
}

const char* kStart =
    "group_name: arm\n"
    "allowed_planning_time: 2.0\n"
    "start_state:\n  joint_state:\n"
    "    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, "
    "panda_joint6, panda_joint7, panda_finger_joint1]\n"
    "    position: [-0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.04]\n";

struct GraspSet {
  ScopedTempDir dir;
  fs::path grasps = dir.path / "grasps.json", start = dir.path / "start.yaml";
  GraspSet() {
    const auto r = run_cli("grasps plan " + quote(kSrc / "data/objects/bracket.stl") +
                           " --hand franka_hand --planner medial-grid --n 30 --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::ofstream(grasps) << r.out;
    std::ofstream(start) << kStart;
  }
  std::string args(const std::string& planner) const {
    return "plan " + robot_args() + " --request " + quote(start) + " --planner " + planner +
           " --grasps " + quote(grasps) +
           " --hand franka_hand --palm-link panda_hand --object " +
           quote(kSrc / "data/objects/bracket.stl") + " --object-pose '0.45 0.3 0.2 0 0 0 1'";
  }
};

TEST(CliPlanGoals, GraspSetReachedByIkRrtAndRrtConnect) {
  GraspSet gs;
  const json grasps = json::parse(std::ifstream(gs.grasps));
  for (const char* planner : {"ikrrt", "rrtc"}) {
    const auto r = run_cli(gs.args(planner) + " --json --seed 2");
    ASSERT_EQ(r.exit_code, 0) << planner << ": " << r.err << r.out;
    const auto j = json::parse(r.out);
    EXPECT_EQ(j["status"], "solved");
    EXPECT_EQ(j["planner"], planner);
    EXPECT_EQ(j["goal_link"], "panda_hand");
    EXPECT_EQ(j["pose_goals"], grasps["grasps"].size());
    ASSERT_TRUE(j.contains("grasp_index"));
    EXPECT_LT(j["grasp_index"].get<std::size_t>(), grasps["grasps"].size());
    EXPECT_GT(j["ik"]["goals"].get<int>(), 0);
    EXPECT_TRUE(j["ik"]["analytic"].get<bool>());  // the Panda: closed form, q7 free
    EXPECT_GE(j["trajectory"]["points"].size(), 2u);
    // Same seed, same answer.
    const auto again = json::parse(run_cli(gs.args(planner) + " --json --seed 2").out);
    EXPECT_EQ(again["path"], j["path"]);
    EXPECT_EQ(again["grasp_index"], j["grasp_index"]);
  }
}

TEST(CliPlanGoals, GraspsThatCannotBeReachedExitOneSayingWhy) {
  GraspSet gs;
  // The object inside the crate: every IK solution collides.
  std::string a = gs.args("rrtc");
  a.replace(a.find("0.45 0.3 0.2"), 12, "0.60 0.0 0.2");
  auto r = run_cli(a);
  EXPECT_EQ(r.exit_code, 1) << r.err << r.out;
  EXPECT_NE(r.out.find("invalid_goal"), std::string::npos) << r.out;
  // Out of reach: no IK solution.
  a = gs.args("ikrrt");
  a.replace(a.find("0.45 0.3 0.2"), 12, "3.00 0.0 0.2");
  r = run_cli(a + " --budget 10");
  EXPECT_EQ(r.exit_code, 1) << r.err << r.out;
  EXPECT_NE(r.out.find("no_ik"), std::string::npos) << r.out;
}

TEST(CliPlanGoals, BadGraspArgumentsAreExitTwo) {
  GraspSet gs;
  std::string a = gs.args("ikrrt");
  auto r = run_cli(a.substr(0, a.find(" --hand")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--grasps needs --hand"), std::string::npos) << r.err;
  r = run_cli(std::string(a).replace(a.find("panda_hand"), 10, "panda_hnd"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--palm-link panda_hnd"), std::string::npos) << r.err;
  // A request with its own goal and --grasps: which one is meant?
  r = run_cli(std::string(a).replace(a.find(quote(gs.start)), quote(gs.start).size(),
                                     quote(kSrc / "data/scenes/panda_table_request.yaml")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("drop one"), std::string::npos) << r.err;
  r = run_cli(std::string(a).replace(a.find("--hand franka_hand"), 18, "--hand barrett_bh8"));
  EXPECT_EQ(r.exit_code, 2) << r.err;  // the grasps' preshape has another joint count
}

TEST(CliPlanGoals, GraspRrtFindsAGraspAndItsMotion) {
  GraspSet gs;
  const std::string args = "plan " + robot_args() + " --request " + quote(gs.start) +
                           " --planner grasp-rrt --hand franka_hand --palm-link panda_hand "
                           "--object " + quote(kSrc / "data/objects/bracket.stl") +
                           " --object-pose '0.45 0.3 0.2 0 0 0 1' --json --seed 3";
  const auto r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_EQ(j["planner"], "grasp-rrt");
  EXPECT_TRUE(j["grasp"]["force_closure"].get<bool>());
  EXPECT_GT(j["grasp"]["epsilon"].get<double>(), 0);
  EXPECT_GE(j["grasp"]["pose"]["orientation"]["w"].get<double>(), 0);
  EXPECT_GE(j["grasp_search"]["hypotheses"].get<int>(), j["grasp_search"]["kept"].get<int>());
  EXPECT_EQ(json::parse(run_cli(args).out)["path"], j["path"]);
  // With a grasp set as well: which goals are meant?
  const auto both = run_cli(args + " --grasps " + quote(gs.grasps));
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("drop --grasps"), std::string::npos) << both.err;
  const auto no_object = run_cli(args.substr(0, args.find(" --object")) + " --json");
  EXPECT_EQ(no_object.exit_code, 2);
}

TEST(CliPlanGoals, PathConstraintKeepsTheHandPointingDown) {
  ScopedTempDir d;
  const fs::path req = d.path / "upright.yaml";
  const std::string goal =
      "goal_constraints:\n"
      "  - position_constraints:\n"
      "      - link_name: panda_hand\n"
      "        constraint_region:\n"
      "          primitive_poses:\n"
      "            - position: {x: 0.5, y: 0.3, z: 0.3}\n"
      "              orientation: {x: 0, y: 0, z: 0, w: 1}\n"
      "    orientation_constraints:\n"
      "      - link_name: panda_hand\n"
      "        orientation: {x: 1, y: 0, z: 0, w: 0}\n";
  auto path = [](double tol) {
    return "path_constraints:\n  orientation_constraints:\n    - link_name: panda_hand\n"
           "      orientation: {x: 1, y: 0, z: 0, w: 0}\n      absolute_x_axis_tolerance: " +
           std::to_string(tol) + "\n      absolute_y_axis_tolerance: " + std::to_string(tol) +
           "\n      absolute_z_axis_tolerance: 3.15\n";
  };
  std::ofstream(req) << kStart << goal << path(0.35);
  auto r = run_cli("plan " + robot_args() + " --request " + quote(req) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_EQ(json::parse(r.out)["status"], "solved");
  // So tight that the start breaks it: refused, saying so.
  std::ofstream(req) << kStart << goal << path(0.01);
  r = run_cli("plan " + robot_args() + " --request " + quote(req));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("invalid_start"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("orientation constraint"), std::string::npos) << r.err;
  // A tolerance missing: the field is named.
  std::string text = std::string(kStart) + goal + path(0.35);
  const auto at = text.find("      absolute_y_axis_tolerance");
  text.erase(at, text.find('\n', at) + 1 - at);
  std::ofstream(req) << text;
  r = run_cli("plan " + robot_args() + " --request " + quote(req));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("absolute_y_axis_tolerance"), std::string::npos) << r.err;
}

TEST(CliPlanGoals, MoveItPoseGoalConstraints) {
  ScopedTempDir d;
  const fs::path req = d.path / "pose_goal.yaml";
  // The hand 25 cm above the table's left half, pointing down, at either of two yaws.
  std::ofstream(req) << kStart
                     << "goal_constraints:\n"
                        "  - position_constraints:\n"
                        "      - header: {frame_id: panda_link0}\n"
                        "        link_name: panda_hand\n"
                        "        target_point_offset: {x: 0, y: 0, z: 0.1034}\n"
                        "        constraint_region:\n"
                        "          primitive_poses:\n"
                        "            - position: {x: 0.5, y: 0.3, z: 0.3}\n"
                        "              orientation: {x: 0, y: 0, z: 0, w: 1}\n"
                        "    orientation_constraints:\n"
                        "      - header: {frame_id: panda_link0}\n"
                        "        link_name: panda_hand\n"
                        "        orientation: {x: 1, y: 0, z: 0, w: 0}\n"
                        "  - position_constraints:\n"
                        "      - link_name: panda_hand\n"
                        "        target_point_offset: {x: 0, y: 0, z: 0.1034}\n"
                        "        constraint_region:\n"
                        "          primitive_poses:\n"
                        "            - position: {x: 0.5, y: 0.3, z: 0.3}\n"
                        "              orientation: {x: 0, y: 0, z: 0, w: 1}\n"
                        "    orientation_constraints:\n"
                        "      - link_name: panda_hand\n"
                        "        orientation: {x: 0.9238795, y: 0.3826834, z: 0, w: 0}\n";
  for (const char* planner : {"rrtc", "ikrrt"}) {
    const auto r = run_cli("plan " + robot_args() + " --request " + quote(req) + " --planner " +
                           planner + " --json");
    ASSERT_EQ(r.exit_code, 0) << planner << ": " << r.err << r.out;
    const auto j = json::parse(r.out);
    EXPECT_EQ(j["pose_goals"], 2);
    EXPECT_EQ(j["goal_link"], "panda_hand");
    EXPECT_GE(j["goal_index"].get<int>(), 0);
  }
  // Another frame than the root: refused, naming the field.
  std::ifstream in(req);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("frame_id: panda_link0"), 21, "frame_id: world_frame");
  std::ofstream(req) << text;
  const auto r = run_cli("plan " + robot_args() + " --request " + quote(req));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("header.frame_id"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pickplan::testing
