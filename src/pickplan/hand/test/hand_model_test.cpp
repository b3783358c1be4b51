#include "pickplan/hand/hand_model.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "pickplan/core/error.hpp"

namespace pickplan::hand {
namespace {

namespace fs = std::filesystem;

TEST(HandModel, ShippedParallelJawsLoadAndMatchTheirAperture) {
  const auto hands = shipped_hands();
  ASSERT_TRUE(hands.count("franka_hand"));
  ASSERT_TRUE(hands.count("robotiq_2f85"));
  for (const std::string name : {"franka_hand", "robotiq_2f85", "soft_gripper"}) {
    SCOPED_TRACE(name);
    const HandModel h = load_hand(hands.at(name));
    EXPECT_EQ(h.name, name);
    ASSERT_GE(h.dof(), 1);
    ASSERT_FALSE(h.closing.empty());
    // Fully open, the two finger collision boxes' inner faces are max_aperture apart.
    robot::RobotData d(h.kinematics);
    robot::forward_kinematics(h.kinematics, d, h.preshape("open"));
    std::vector<double> inner;
    for (const auto& l : h.kinematics.links) {
      if (l.parent_joint < 0) continue;
      const int li = h.kinematics.find_link(l.name);
      for (const auto& g : l.collision) {
        const Vec3 c = d.link_poses[li] * g.origin.translation();
        inner.push_back(std::abs(c.y()) - 0.5 * g.size.y());
      }
    }
    ASSERT_EQ(inner.size(), 2u);
    EXPECT_NEAR(inner[0] + inner[1], h.max_aperture, 1e-12);
    // Closing moves the fingers together.
    std::vector<double> q = h.preshape("open");
    for (const auto& c : h.closing) q[c.q_index] += c.direction * 0.01;
    robot::forward_kinematics(h.kinematics, d, q);
    double closer = 0;
    for (const auto& l : h.kinematics.links) {
      if (l.parent_joint < 0) continue;
      closer += std::abs(d.link_poses[h.kinematics.find_link(l.name)].translation().y());
    }
    EXPECT_NEAR(closer, h.max_aperture - 0.02, 1e-12);
    EXPECT_GT(h.tcp.translation().z(), 0.05);
  }
  EXPECT_THROW(load_hand_by_name("no_such_hand"), InputError);
}

struct Tmp {
  fs::path dir = fs::temp_directory_path() / ("pickplan-hand-" + std::to_string(::getpid()));
  Tmp() {
    fs::create_directories(dir);
    fs::copy_file(shipped_hands().at("franka_hand").parent_path() / "franka_hand.urdf",
                  dir / "franka_hand.urdf", fs::copy_options::overwrite_existing);
  }
  ~Tmp() { fs::remove_all(dir); }
  std::string error(const std::string& yaml) const {
    const auto p = dir / "h.yaml";
    std::ofstream(p) << yaml;
    try {
      load_hand(p);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

std::string sub(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

const std::string kGood =
    "name: h\nurdf: franka_hand.urdf\ntcp: {parent: hand, position: {x: 0, y: 0, z: 0.1}}\n"
    "closing:\n  - {joint: finger_joint1, direction: -1}\n"
    "preshapes:\n  open: {finger_joint1: 0.04}\nmax_aperture: 0.08\n";

TEST(HandModel, BadHandFilesNameFileAndField) {
  Tmp t;
  EXPECT_EQ(t.error(kGood), "");
  auto expect = [&](const std::string& yaml, const std::string& part) {
    const std::string e = t.error(yaml);
    EXPECT_NE(e.find(part), std::string::npos) << "got: " << e;
    EXPECT_NE(e.find("h.yaml"), std::string::npos) << e;
  };
  std::string y = kGood;
  expect(sub(y, "joint: finger_joint1", "joint: finger_joint9"),
         "closing[0].joint: joint 'finger_joint9' is not in");
  expect(sub(y, "open: {finger_joint1: 0.04}", "open: {finger_joint1: 0.07}"),
         "preshapes.open.finger_joint1: 0.070000 is outside the joint limits");
  expect(sub(y, "max_aperture: 0.08", "max_aperture: .nan"), "max_aperture");
  expect(sub(y, "joint: finger_joint1", "joint: finger_joint2"), "mimic");
  expect(y + "colour: red\n", "colour: unknown key");
  expect(sub(y, "parent: hand", "parent: wrist"), "tcp.parent");
  expect("name: h\n", "urdf: missing");
  expect("name: [\n", "malformed YAML");
  // A URDF with a joint cycle and one with NaN limits: the URDF error surfaces.
  std::ofstream(t.dir / "cycle.urdf")
      << "<robot name='c'><link name='a'/><link name='b'/>"
         "<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>"
         "<joint name='k' type='fixed'><parent link='b'/><child link='a'/></joint></robot>";
  expect(sub(y, "franka_hand.urdf", "cycle.urdf"), "cycle");
  std::ofstream(t.dir / "nan.urdf")
      << "<robot name='n'><link name='hand'/><link name='f'/>"
         "<joint name='finger_joint1' type='prismatic'><parent link='hand'/><child link='f'/>"
         "<limit lower='0' upper='nan'/></joint></robot>";
  const std::string e = t.error(sub(y, "franka_hand.urdf", "nan.urdf"));
  EXPECT_NE(e.find("nan.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;
}

}  // namespace
}  // namespace pickplan::hand
