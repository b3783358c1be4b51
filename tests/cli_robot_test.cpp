// `pickplan robot check` end to end.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(CliRobot, CheckPanda) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto r =
      run_cli("robot check " + quote(shared_data() / "robots/panda/panda.urdf") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["dof"], 7);
  EXPECT_EQ(j["root"], "panda_link0");
  EXPECT_EQ(j["missing_meshes"], 0);
}

TEST(CliRobot, BrokenDescriptionsExplained) {
  ScopedTempDir d;
  // Malformed: a cycle → exit 2 naming file and line.
  const auto cyc = d.path / "cycle.urdf";
  std::ofstream(cyc) << "<robot name='r'>\n<link name='a'/><link name='b'/>\n"
                        "<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>\n"
                        "<joint name='k' type='fixed'><parent link='b'/><child link='a'/></joint>\n"
                        "</robot>\n";
  auto r = run_cli("robot check " + quote(cyc));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cycle"), std::string::npos) << r.err;
  // A millimetre mesh without scale, a missing mesh, a link without geometry.
  const auto mesh = d.path / "big.stl";
  ASSERT_EQ(run_cli("mesh generate box " + quote(mesh) + " --unit mm").exit_code, 0);
  const auto urdf = d.path / "arm.urdf";
  std::ofstream(urdf)
      << "<robot name='arm'>\n"
         "<link name='base'><collision><geometry><mesh "
         "filename='big.stl'/></geometry></collision></link>\n"
         "<link name='tool'><collision><geometry><mesh "
         "filename='package://nowhere/gone.stl'/></geometry></collision></link>\n"
         "<link name='bare'><visual><geometry><sphere radius='0.01'/></geometry></visual></link>\n"
         "<joint name='j1' type='revolute'><parent link='base'/><child link='tool'/><axis xyz='0 0 "
         "1'/>"
         "<limit lower='-1' upper='1' effort='1'/></joint>\n"
         "<joint name='j2' type='fixed'><parent link='tool'/><child link='bare'/></joint>\n"
         "</robot>\n";
  r = run_cli("robot check " + quote(urdf) + " --json");
  EXPECT_EQ(r.exit_code, 2);  // a mesh is missing
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["missing_meshes"], 1);
  const std::string issues = j["issues"].dump();
  EXPECT_NE(issues.find("probably millimetres"), std::string::npos) << issues;
  EXPECT_NE(issues.find("gone.stl"), std::string::npos) << issues;
  EXPECT_NE(issues.find("'bare' has visual but no collision geometry"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find("no velocity limit"), std::string::npos) << issues;
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

TEST(CliHand, ListAndInfo) {
  auto r = run_cli("hand list --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  std::vector<std::string> names;
  for (const auto& h : j["hands"]) {
    names.push_back(h["name"]);
    EXPECT_TRUE(fs::exists(h["file"].get<std::string>()));
  }
  EXPECT_NE(std::find(names.begin(), names.end(), "franka_hand"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "robotiq_2f85"), names.end());
  r = run_cli("hand info franka_hand --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto info = json::parse(r.out);
  EXPECT_NEAR(info["max_aperture_m"].get<double>(), 0.08, 1e-12);
  EXPECT_TRUE(info["preshapes"].contains("open"));
  EXPECT_EQ(info["joints"].size(), 1u);
  r = run_cli("hand info no_such_hand --json");
  EXPECT_EQ(r.exit_code, 2);
  ScopedTempDir d;
  std::ofstream(d.path / "bad.yaml") << "name: x\nurdf: missing.urdf\n";
  r = run_cli("hand info " + quote(d.path / "bad.yaml"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("bad.yaml"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pickplan::testing

namespace pickplan::testing {
namespace {

TEST(CliGrasp, EvalOnGeneratedBoxAndBadInput) {
  ScopedTempDir d;
  const auto box = d.path / "box.stl";
  ASSERT_EQ(run_cli("mesh generate box " + quote(box) +
                    " --size-x 0.04 --size-y 0.04 --size-z 0.06 --unit mm")
                .exit_code,
            0);
  auto r =
      run_cli("grasp eval " + quote(box) + " --hand franka_hand --pose \"0 0 0 1 0 0 0\" --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  for (const char* k : {"contacts", "force_closure", "epsilon", "volume", "collision"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_TRUE(j["force_closure"].get<bool>());
  EXPECT_FALSE(j["collision"].get<bool>());
  EXPECT_EQ(j["contacts"].size(), 8u);
  EXPECT_GT(j["epsilon"].get<double>(), 0);
  // Bad pose, unknown hand, unknown preshape: exit 2 with a reason.
  r = run_cli("grasp eval " + quote(box) + " --hand franka_hand --pose \"0 0 0 1 0 0\"");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("7 finite numbers"), std::string::npos) << r.err;
  r = run_cli("grasp eval " + quote(box) + " --hand franka_hand --pose \"0 0 0 2 0 0 0\"");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("grasp eval " + quote(box) + " --hand nobody --pose \"0 0 0 1 0 0 0\"");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("grasp eval " + quote(box) +
              " --hand franka_hand --preshape fist --pose \"0 0 0 1 0 0 0\"");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no preshape 'fist'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pickplan::testing
