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
  EXPECT_NE(r.err.find("cycle.urdf:4: joint 'k' is on a cycle"), std::string::npos) << r.err;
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

TEST(CliRobot, ShippedRobotsPassWithTheirSrdf) {
  for (const std::string name : {"panda", "ur5", "youbot"}) {
    const fs::path dir = fs::path(PICKPLAN_SOURCE_DIR) / "data/robots" / name;
    const auto r = run_cli("robot check " + quote(dir / (name + ".urdf")) + " --srdf " +
                           quote(dir / (name + ".srdf")) + " --json");
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const auto j = json::parse(r.out);
    EXPECT_EQ(j["robot"], name);
    EXPECT_EQ(j["missing_meshes"], 0);
    EXPECT_TRUE(j["issues"].empty()) << name << ": " << j["issues"].dump();
    EXPECT_TRUE(j["srdf"]["problems"].empty());
    bool arm = false;
    for (const auto& g : j["srdf"]["groups"]) {
      if (g["name"] == "arm") {
        arm = true;
        EXPECT_EQ(g["joints"].size(), name == "panda" ? 7u : name == "ur5" ? 6u : 5u);
      }
    }
    EXPECT_TRUE(arm) << name;
    EXPECT_EQ(j["srdf"]["end_effectors"].size(), 1u);
    EXPECT_GE(j["srdf"]["disabled_collisions"].get<int>(), 6);
  }
}

// A small valid arm; each bad-input case below breaks one line of it.
const char* kArm =
    "<robot name='arm'>\n"  // 1
    "<link name='base'><collision><geometry><box size='0.1 0.1 0.1'/></geometry></collision>"
    "</link>\n"  // 2
    "<link name='tool'><collision><geometry><sphere radius='0.05'/></geometry></collision>"
    "</link>\n"                                                                     // 3
    "<joint name='j1' type='revolute'><parent link='base'/><child link='tool'/>\n"  // 4
    "<origin xyz='0 0 0.3'/><axis xyz='0 0 1'/>\n"                                  // 5
    "<limit lower='-1' upper='1' velocity='1' effort='1'/></joint>\n"               // 6
    "</robot>\n";

std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(CliRobot, BadInputNamesFileLineAndElement) {
  ScopedTempDir d;
  struct Case {
    std::string name, from, to, expect;
  };
  const std::vector<Case> cases = {
      {"mesh.urdf", "<sphere radius='0.05'/>", "<mesh filename='meshes/missing.stl'/>",
       "mesh.urdf:3: link 'tool' <collision> <mesh>: collision mesh not found"},
      {"type.urdf", "type='revolute'", "type='floating'",
       "type.urdf:4: joint 'j1' has type 'floating'"},
      {"nan.urdf", "xyz='0 0 0.3'", "xyz='0 nan 0.3'",
       "nan.urdf:5: joint 'j1' <origin> xyz='0 nan 0.3' is not finite"},
      {"self.urdf", "<parent link='base'/>", "<parent link='tool'/>",
       "self.urdf:4: joint 'j1' joins a link to itself"},
  };
  for (const auto& c : cases) {
    const auto path = d.path / c.name;
    std::ofstream(path) << with(kArm, c.from, c.to);
    const auto r = run_cli("robot check " + quote(path) + " --json");
    EXPECT_EQ(r.exit_code, 2) << c.name;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
  }
  // The valid arm passes; an SRDF naming unknown links does not.
  const auto urdf = d.path / "arm.urdf";
  std::ofstream(urdf) << kArm;
  ASSERT_EQ(run_cli("robot check " + quote(urdf)).exit_code, 0);
  const auto srdf = d.path / "arm.srdf";
  std::ofstream(srdf) << "<robot name='arm'>\n"
                         "<group name='arm'><chain base_link='base' tip_link='tool'/></group>\n"
                         "<disable_collisions link1='base' link2='ghost' reason='Adjacent'/>\n"
                         "<end_effector name='e' group='arm' parent_link='wrist'/>\n"
                         "</robot>\n";
  const auto r = run_cli("robot check " + quote(urdf) + " --srdf " + quote(srdf) + " --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("arm.srdf:3: <disable_collisions> names link 'ghost'"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("arm.srdf:4: end_effector 'e' names link 'wrist'"), std::string::npos)
      << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["srdf"]["problems"].size(), 2u);
  // Malformed SRDF: exit 2 with the line.
  std::ofstream(srdf) << "<robot name='arm'>\n<group name='arm'>\n</robot>\n";
  const auto bad = run_cli("robot check " + quote(urdf) + " --srdf " + quote(srdf));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("arm.srdf:"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("malformed XML"), std::string::npos) << bad.err;
}

TEST(CliRobot, ExplainsScaleMistakesFrozenJointsAndBareLinks) {
  ScopedTempDir d;
  // Millimetres: a 300 mm offset written as 300, a 100 mm box as 100.
  std::string text = with(kArm, "xyz='0 0 0.3'", "xyz='0 0 300'");
  text = with(text, "size='0.1 0.1 0.1'", "size='100 100 100'");
  // A limit without lower/upper: the joint cannot move. A moving link without geometry.
  text = with(text, "lower='-1' upper='1' ", "");
  text = with(text, "<collision><geometry><sphere radius='0.05'/></geometry></collision>", "");
  const auto path = d.path / "mm.urdf";
  std::ofstream(path) << text;
  const auto r = run_cli("robot check " + quote(path) + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;  // loadable, but explained
  const std::string issues = json::parse(r.out)["issues"].dump();
  EXPECT_NE(issues.find("joint 'j1' <origin> is 300 m from its parent link: probably millimetres"),
            std::string::npos)
      << issues;
  EXPECT_NE(issues.find("link 'base': collision shape at line 2 is 100 m"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find("joint 'j1' has lower = upper = 0: it cannot move"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find("link 'tool' moves (joint 'j1') but has no collision geometry"),
            std::string::npos)
      << issues;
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
