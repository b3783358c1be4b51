// `pickplan sim grasp` end to end on the shipped demo bracket: a grasp planned by
// `grasps plan` judged in physics, the same verdict from --pose and from --grasps, exit codes
// and messages for bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kBracket = fs::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl";

std::string pose_text(const json& p) {
  const auto& t = p["position"];
  const auto& q = p["orientation"];
  std::ostringstream s;
  s.precision(17);
  s << t["x"].get<double>() << " " << t["y"].get<double>() << " " << t["z"].get<double>() << " "
    << q["x"].get<double>() << " " << q["y"].get<double>() << " " << q["z"].get<double>() << " "
    << q["w"].get<double>();
  return s.str();
}

TEST(CliSim, PlannedGraspsOfTheBracketAreJudgedTheSameFromPoseAndFile) {
  ScopedTempDir d;
  const auto plan = run_cli("grasps plan " + quote(kBracket) +
                            " --hand franka_hand --planner medial-grid --n 5 --seed 3 --json");
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const auto grasps = d.path / "g.json";
  std::ofstream(grasps) << plan.out;
  const auto all = run_cli("sim grasp " + quote(kBracket) + " --hand franka_hand --grasps " +
                           quote(grasps) + " --mass 0.02 --json");
  ASSERT_NE(all.exit_code, 2) << all.err;
  const auto j = json::parse(all.out);
  const int n = static_cast<int>(json::parse(plan.out)["grasps"].size());
  ASSERT_GE(n, 1);
  EXPECT_EQ(j["simulated"], n);
  EXPECT_GE(j["holds"].get<int>(), 1) << all.out;  // a 20 g bracket in a 70 N grip
  EXPECT_EQ(all.exit_code, j["holds"] == n ? 0 : 1);
  EXPECT_EQ(j["decomposition"]["pieces"].get<int>() >= 2, true);
  EXPECT_LE(j["decomposition"]["volume_error"].get<double>(), 0.03);
  // Grasp 0 again, by --pose: the same verdict and numbers.
  const auto g0 = json::parse(plan.out)["grasps"][0];
  const auto one = run_cli("sim grasp " + quote(kBracket) + " --hand franka_hand --pose \"" +
                           pose_text(g0["pose"]) + "\" --preshape " +
                           g0["preshape"].get<std::string>() + " --mass 0.02 --json");
  ASSERT_NE(one.exit_code, 2) << one.err;
  const auto r0 = json::parse(one.out)["results"][0];
  const auto f0 = j["results"][0];
  EXPECT_EQ(r0["holds"], f0["holds"]);
  EXPECT_EQ(r0["steps"], f0["steps"]);
  EXPECT_NEAR(r0["max_translation_m"].get<double>(), f0["max_translation_m"].get<double>(), 1e-9);
}

TEST(CliSim, BadInputExitsTwoWithAMessage) {
  ScopedTempDir d;
  const std::string base = "sim grasp " + quote(kBracket) + " --hand franka_hand";
  auto r = run_cli(base);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--pose"), std::string::npos) << r.err;
  r = run_cli(base + " --pose \"0 0 0 1 0 0\"");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("7 finite numbers"), std::string::npos) << r.err;
  r = run_cli(base + " --grasps " + quote(d.path / "missing.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--grasps " + (d.path / "missing.json").string() + ": no such file"),
            std::string::npos)
      << r.err;
  std::ofstream(d.path / "wrong.json") << R"({"grasps": [{"pose": {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}, "preshape_q": [0.04, 0.01]}]})";
  r = run_cli(base + " --grasps " + quote(d.path / "wrong.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("another hand"), std::string::npos) << r.err;
  r = run_cli(base + " --pose \"0 0 0 0 0 0 1\" --mass -1");
  EXPECT_EQ(r.exit_code, 2);
  for (const char* flag : {"--mass", "--density", "--budget"}) {
    for (const char* bad : {"nan", "inf"}) {
      r = run_cli(base + " --pose \"0 0 0 0 0 0 1\" " + flag + " " + bad);
      EXPECT_EQ(r.exit_code, 2) << flag << " " << bad << ": " << r.err;
      EXPECT_NE(r.err.find("must be a finite number"), std::string::npos) << r.err;
    }
  }
  r = run_cli("sim grasp " + quote(d.path / "nothing.stl") + " --hand franka_hand --pose \"0 0 0 0 0 0 1\"");
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace pickplan::testing
