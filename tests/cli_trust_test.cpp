// Bad input of every kind is exit 2 with a message naming what is wrong and the fix: folders
// given as files, hand files of the wrong shape, ids out of range, mistyped commands and
// options, meshes that do not load or lie outside the robot's folder; robot acm's SRDF is
// valid XML for any link name and its time is bounded.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kPanda = quote(kSrc / "data/robots/panda/panda.urdf");

void expect_bad_input(const std::string& args, const std::string& part) {
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(part), std::string::npos) << args << "\nstderr: " << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

TEST(CliTrust, FoldersAsFilesAreBadInput) {
  ScopedTempDir d;
  const std::string dir = quote(d.path);
  expect_bad_input("robot check " + dir, "is a folder, not a URDF file");
  expect_bad_input("robot acm " + dir, "is a folder, not a URDF file");
  expect_bad_input("robot check " + kPanda + " --srdf " + dir, "is a folder, not an SRDF file");
  expect_bad_input("hand info " + dir, "is a folder, not a hand file");
}

TEST(CliTrust, HandFilesOfTheWrongShapeNameTheKey) {
  ScopedTempDir d;
  const std::string good = minimal_hand_yaml(d.path);
  const auto yaml = d.path / "h.yaml";
  std::ofstream(yaml) << good;
  ASSERT_EQ(run_cli("hand info " + quote(yaml)).exit_code, 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {good + "contact: 5\n", "h.yaml:9: contact: expected a mapping"},
      {good + "contact: [1, 2]\n", "contact: expected a mapping"},
      {good + "contact: {materail: plastic}\n", "did you mean 'material'?"},
      {good + "contact: {torsional_friction: -1}\n", "contact.torsional_friction"},
      {good + "contact: {friction: 1e300}\n", "contact.friction: '1e300' is out of range"},
      {good + "max_aperture: 0.05\n", "max_aperture: given twice"},
      {good + "default_preshape: opn\n",
       "h.yaml:9: default_preshape: 'opn' is not one of preshapes: (did you mean 'open'?)"},
      {good + "default_preshape: [open]\n", "default_preshape: expected a non-empty string"},
      {good + "closing: [5]\n", "closing: given twice"},
      {"name: h\nurdf: franka_hand.urdf\ntcp: 5\n", "h.yaml:3: tcp: expected a mapping"},
  };
  for (const auto& [text, part] : cases) {
    std::ofstream(yaml) << text;
    expect_bad_input("hand info " + quote(yaml), part);
  }
  std::ofstream(yaml) << "name: h\nurdf: franka_hand.urdf\ntcp: {parent: hand}\nclosing: [5]\n";
  expect_bad_input("hand info " + quote(yaml), "h.yaml:4: closing[0]: expected a mapping");
}

TEST(CliTrust, IdsAndSeedsOutOfRangeAreRefused) {
  ScopedTempDir d;
  const std::string db = " --db " + quote(d.path / "g.db");
  for (const char* run : {"-5", "0", "9223372036854775808", "1.5"})
    expect_bad_input(std::string("grasps list --run ") + run + db, "1 ... 9223372036854775807");
  expect_bad_input("grasps export --run -1" + db, "1 ... 9223372036854775807");
  expect_bad_input("grasps show 0" + db, "1 ... 9223372036854775807");
  expect_bad_input("grasps show -- -3" + db, "1 ... 9223372036854775807");
  expect_bad_input("robot acm " + kPanda + " --seed -1", "0 ... 2^64-1");
  EXPECT_FALSE(fs::exists(d.path / "g.db"));
}

TEST(CliTrust, MistypedWordsAreNamedWithTheNearestValidOne) {
  expect_bad_input("mesh infp x.stl",
                   "'infp' is not a command of 'pickplan mesh' (did you mean 'info'?)");
  expect_bad_input("mesj info x.stl",
                   "'mesj' is not a command of 'pickplan' (did you mean 'mesh'?)");
  expect_bad_input("grasp plan x.stl", "(did you mean 'pickplan grasps plan'?)");
  expect_bad_input("-v robot chekc " + kPanda, "'chekc' is not a command of 'pickplan robot'");
  const std::string part = quote(kSrc / "data/objects/bracket.stl");
  expect_bad_input("grasps plan " + part + " --hand franka_hand --planer medial",
                   "unknown option '--planer' for 'pickplan grasps plan' (did you mean "
                   "'--planner'?)");
  expect_bad_input("grasps plan " + part + " --hand franka_hand --planner medial-gird",
                   "unknown planner 'medial-gird' (did you mean 'medial-grid'?)");
  expect_bad_input("grasps plan " + part + " --hand franka_hnd --planner medial",
                   "did you mean 'franka_hand'?");
  expect_bad_input("robot check " + kPanda + " --jsn", "(did you mean '--json'?)");
  // Nothing close: the valid words are listed.
  expect_bad_input("mesh zzzzzz", "its commands: info");
  // Valid command lines are untouched.
  EXPECT_EQ(run_cli("-v robot check " + kPanda + " --json").exit_code, 0);
  EXPECT_EQ(run_cli("mesh --help").exit_code, 0);
}

TEST(CliTrust, AcmSrdfIsValidForAnyLinkNameAndItsTimeIsBounded) {
  ScopedTempDir d;
  const std::string box = "<collision><geometry><box size='0.1 0.1 0.1'/></geometry></collision>";
  const auto urdf = d.path / "odd.urdf";
  std::ofstream(urdf) << "<robot name='odd'><link name='a&amp;b'>" << box
                      << "</link><link name='c&lt;d'>" << box << "</link>"
                      << "<joint name='j' type='revolute'><parent link='a&amp;b'/>"
                         "<child link='c&lt;d'/><origin xyz='0 0 0.3'/>"
                         "<limit lower='-1' upper='1' velocity='1'/></joint></robot>";
  auto r = run_cli("robot acm " + quote(urdf) + " --samples 20");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("link1=\"a&amp;b\""), std::string::npos) << r.out;
  std::ofstream(d.path / "odd.srdf") << r.out;
  r = run_cli("robot check " + quote(urdf) + " --srdf " + quote(d.path / "odd.srdf"));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;

  expect_bad_input("robot acm " + kPanda + " --samples 2147483647",
                   "--samples 2147483647: give 1 ... 1000000 samples");
  expect_bad_input("robot acm " + kPanda + " --budget 0", "--budget");
  // A 5,000-link chain is refused before its 12.5 million pairs are listed.
  std::ofstream chain(d.path / "chain.urdf");
  chain << "<robot name='chain'>";
  for (int i = 0; i < 5000; ++i) {
    chain << "<link name='l" << i << "'>" << box << "</link>";
    if (i > 0)
      chain << "<joint name='j" << i << "' type='revolute'><parent link='l" << i - 1
            << "'/><child link='l" << i << "'/><limit lower='-1' upper='1'/></joint>";
  }
  chain << "</robot>";
  chain.close();
  expect_bad_input("robot acm " + quote(d.path / "chain.urdf"),
                   "has 5000 links with collision geometry; the self-collision matrix takes at "
                   "most 500 ");
  r = run_cli("robot acm " + kPanda + " --samples 1000000 --budget 1.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(" samples of 1000000 (the budget ran out), seed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("warning: --budget 1.5 s ran out after"), std::string::npos) << r.err;
}

TEST(CliTrust, RobotCheckMeshesLoadAndStayInTheRobotsFolder) {
  ScopedTempDir d;
  fs::create_directories(d.path / "robot");
  fs::create_directories(d.path / "ext/meshes");
  ASSERT_EQ(run_cli("mesh generate box " + quote(d.path / "outside.stl")).exit_code, 0);
  fs::copy_file(d.path / "outside.stl", d.path / "ext/meshes/box.stl");
  std::ofstream(d.path / "robot/broken.stl") << "not a mesh";
  auto urdf_with = [&](const std::string& filename) {
    const auto p = d.path / "robot/r.urdf";
    std::ofstream(p) << "<robot name='r'><link name='a'><collision><geometry><mesh filename='"
                     << filename << "'/></geometry></collision></link></robot>\n";
    return quote(p);
  };
  // Exists but does not load: the same verdict as robot acm (exit 2).
  auto urdf = urdf_with("broken.stl");
  auto r = run_cli("robot check " + urdf + " --json");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_EQ(json::parse(r.out)["unreadable_meshes"], 1);
  EXPECT_NE(r.err.find("r.urdf:1: link 'a' <collision> <mesh>: cannot load"), std::string::npos)
      << r.err;
  EXPECT_EQ(run_cli("robot acm " + urdf).exit_code, 2);
  // ../ leaves the robot's folder: a warning, in text and JSON.
  urdf = urdf_with("../outside.stl");
  r = run_cli("robot check " + urdf + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto j = json::parse(r.out);
  ASSERT_EQ(j["warnings"].size(), 1u) << r.out;
  EXPECT_NE(j["warnings"][0].get<std::string>().find("outside the robot's folder"),
            std::string::npos);
  r = run_cli("robot check " + urdf);
  EXPECT_NE(r.out.find("warning: "), std::string::npos) << r.out;
  // package://NAME through --package or ROS_PACKAGE_PATH: inside its package, no warning.
  urdf = urdf_with("package://ext/meshes/box.stl");
  r = run_cli("robot check " + urdf + " --json --package ext=" + quote(d.path / "ext"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out)["warnings"].empty()) << r.out;
  r = run_cli("robot check " + urdf + " --json", "ROS_PACKAGE_PATH=" + quote(d.path));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out)["warnings"].empty()) << r.out;
  // Not mapped: found by the walk up from the URDF's folder, outside it: a warning.
  r = run_cli("robot check " + urdf + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["warnings"].size(), 1u) << r.out;
  expect_bad_input("robot check " + urdf + " --package ext", "expected NAME=DIR");
  expect_bad_input("robot check " + urdf_with("package://../outside.stl"),
                   "'..' is not a package name");
}

}  // namespace
}  // namespace pickplan::testing
