// `pickplan hand` / `pickplan grasp eval` with the articulated shipped hands.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

using nlohmann::json;

TEST(CliHands, ShippedHandsListedWithTheirPreshapes) {
  auto r = run_cli("hand list --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> names;
  const auto list = json::parse(r.out);
  for (const auto& h : list["hands"]) names.insert(h["name"].get<std::string>());
  for (const char* n : {"franka_hand", "robotiq_2f85", "soft_gripper", "barrett_bh8", "armar_hand"})
    EXPECT_TRUE(names.count(n)) << n;
  r = run_cli("hand info armar_hand --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["dof"], 8);
  for (const char* p :
       {"power_spherical", "power_cylindrical", "hook", "precision_pinch", "precision_tripod"})
    EXPECT_TRUE(j["preshapes"].contains(p)) << p;
}

TEST(CliHands, BarrettApproachesAndGraspsTheDemoPart) {
  const std::string part =
      quote(std::filesystem::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl");
  auto r = run_cli("grasp eval " + part +
                   " --hand barrett_bh8 --preshape power_cylindrical --approach"
                   " --pose \"0.02 0.015 0.2 1 0 0 0\" --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  EXPECT_TRUE(j["force_closure"].get<bool>());
  EXPECT_EQ(j["fingers_touching"], 3);
  EXPECT_GT(j["approach_travel_m"].get<double>(), 0.1);
  EXPECT_FALSE(j["collision"].get<bool>());
  // Without --approach, the hand placed 20 cm above touches nothing.
  r = run_cli("grasp eval " + part +
              " --hand barrett_bh8 --preshape power_cylindrical --pose \"0.02 0.015 0.2 1 0 0 0\" "
              "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_FALSE(j["force_closure"].get<bool>());
  EXPECT_EQ(j["fingers_touching"], 0);
}

TEST(CliHands, ArticulatedHandsDefaultToTheirFilesPreshape) {
  for (const char* h : {"barrett_bh8", "armar_hand"}) {
    const auto r = run_cli(std::string("hand info ") + h + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(json::parse(r.out)["default_preshape"], "power_cylindrical") << h;
  }
  EXPECT_EQ(json::parse(run_cli("hand info franka_hand --json").out)["default_preshape"], "open");
  // Without --preshape, the planners' candidates and grasp eval open to it.
  const std::string part =
      quote(std::filesystem::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl");
  auto r = run_cli("grasps plan " + part +
                   " --hand barrett_bh8 --planner surface-normal --n 3 --seed 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json::parse(r.out);
  ASSERT_FALSE(j["grasps"].empty());
  for (const auto& g : j["grasps"]) EXPECT_EQ(g["preshape"], "power_cylindrical");
  r = run_cli("grasp eval " + part + " --hand barrett_bh8 --approach"
              " --pose \"0.02 0.015 0.2 1 0 0 0\" --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["preshape"], "power_cylindrical");
}

TEST(CliHands, MustardBottleWithTheBarrettHandsDefaultPreshape) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto bottle = shared_data() / "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj";
  const auto r = run_cli("grasps plan " + quote(bottle) +
                         " --hand barrett_bh8 --planner surface-normal --n 100 --budget 10 "
                         "--seed 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["status"], "ok") << "100 grasps within the budget";
  EXPECT_EQ(j["distinct_fc"], 100);
  for (const auto& g : j["grasps"]) EXPECT_EQ(g["preshape"], "power_cylindrical");
}

}  // namespace
}  // namespace pickplan::testing
