// `pickplan grasp eval ... --robust` end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

using nlohmann::json;

const char* kTopDown = " --hand franka_hand --pose \"0 0 0 1 0 0 0\"";

TEST(CliGraspRobust, RobustFieldsAreSeededAndReproducible) {
  ScopedTempDir d;
  const auto sphere = d.path / "sphere.obj";
  ASSERT_EQ(run_cli("mesh generate sphere " + quote(sphere) + " --radius 0.03").exit_code, 0);
  const std::string args =
      "grasp eval " + quote(sphere) + kTopDown + " --robust --robust-samples 60 --seed 7 --json";
  const auto a = run_cli(args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto j = json::parse(a.out);
  for (const char* k : {"robust_epsilon", "robust_fc_fraction", "robust_samples", "seed",
                        "robust_min_epsilon", "robust_max_epsilon", "robust_std_epsilon"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["robust_samples"], 60);
  EXPECT_EQ(j["seed"], 7);
  const double fc = j["robust_fc_fraction"], re = j["robust_epsilon"];
  EXPECT_GT(fc, 0.5);  // a centred grasp on a sphere survives most 5 mm / 0.05 rad errors
  EXPECT_LE(fc, 1.0);
  EXPECT_GT(re, 0);
  EXPECT_LE(j["robust_min_epsilon"].get<double>(), re);
  EXPECT_GE(j["robust_max_epsilon"].get<double>(), re);
  // Same seed → the same figures; another seed → other samples.
  const auto b = json::parse(run_cli(args).out);
  EXPECT_EQ(b["robust_epsilon"], j["robust_epsilon"]);
  EXPECT_EQ(b["robust_std_epsilon"], j["robust_std_epsilon"]);
  const auto c = json::parse(run_cli("grasp eval " + quote(sphere) + kTopDown +
                                     " --robust --robust-samples 60 --seed 8 --json")
                                 .out);
  EXPECT_EQ(c["seed"], 8);
  EXPECT_NE(c["robust_std_epsilon"], j["robust_std_epsilon"]);
  // Without --robust there are no robust fields.
  const auto plain = json::parse(run_cli("grasp eval " + quote(sphere) + kTopDown + " --json").out);
  EXPECT_FALSE(plain.contains("robust_epsilon"));
  EXPECT_EQ(plain["epsilon"], j["epsilon"]);
  // One unperturbed sample is the plain ε.
  const auto one = json::parse(run_cli("grasp eval " + quote(sphere) + kTopDown +
                                       " --robust --robust-samples 1 --robust-position-sigma 0 "
                                       "--robust-rotation-sigma 0 --robust-friction-sigma 0 --json")
                                   .out);
  EXPECT_EQ(one["robust_epsilon"], plain["epsilon"]);
  EXPECT_EQ(one["robust_fc_fraction"], 1.0);
}

TEST(CliGraspRobust, BadRobustOptionsExitTwo) {
  ScopedTempDir d;
  const auto box = d.path / "box.stl";
  ASSERT_EQ(run_cli("mesh generate box " + quote(box)).exit_code, 0);
  const std::string base = "grasp eval " + quote(box) + kTopDown;
  struct Case {
    const char* args;
    const char* message;
  };
  for (const Case& c :
       {Case{" --robust --robust-samples 0", "--robust-samples"},
        Case{" --robust --robust-samples many", "--robust-samples"},
        Case{" --robust --seed -1", "--seed"},
        Case{" --robust --seed 18446744073709551616", "--seed"},
        Case{" --seed 3", "requires --robust"}, Case{" --robust-samples 10", "requires --robust"},
        Case{" --robust --robust-position-sigma -0.001", "finite number >= 0"},
        Case{" --robust --robust-friction-sigma nan", "finite number >= 0"}}) {
    const auto r = run_cli(base + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
  }
}

TEST(CliGraspRobust, YcbMustardBottleSideGrasp) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  // From +x toward −x (TCP z = −x), fingers closing along y across the 58 mm wide bottle.
  const auto mesh = shared_data() / "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj";
  const auto r = run_cli("grasp eval " + quote(mesh) +
                         " --hand franka_hand --pose \"0.02 -0.008 -0.006 0 -0.7071068 0 "
                         "0.7071068\" --robust --seed 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  ASSERT_TRUE(j["valid"].get<bool>());
  EXPECT_EQ(j["robust_samples"], 25);
  EXPECT_EQ(j["seed"], 3);
  const double fc = j["robust_fc_fraction"];
  EXPECT_GT(fc, 0.0);
  EXPECT_LE(fc, 1.0);
  EXPECT_GT(j["robust_epsilon"].get<double>(), 0);
  EXPECT_LE(j["robust_epsilon"].get<double>(), j["robust_max_epsilon"].get<double>());
}

}  // namespace
}  // namespace pickplan::testing
