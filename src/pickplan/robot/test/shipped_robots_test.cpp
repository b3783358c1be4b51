// The robots the project ships in data/robots: each loads with its SRDF, and its forward
// kinematics equals the published kinematics (and the shared Panda description).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pickplan/core/rng.hpp"
#include "pickplan/robot/srdf.hpp"
#include "test_support.hpp"

namespace pickplan::robot {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

fs::path shipped(const std::string& name) {
  return fs::path(PICKPLAN_SOURCE_DIR) / "data/robots" / name / (name + ".urdf");
}

double pose_distance(const Pose& a, const Pose& b) {
  return std::max((a.translation() - b.translation()).norm(),
                  (a.linear() - b.linear()).cwiseAbs().maxCoeff());
}

TEST(ShippedRobots, LoadWithTheirSrdf) {
  for (const std::string name : {"panda", "ur5", "youbot"}) {
    const auto m = load_urdf(shipped(name));
    const auto srdf_path = shipped(name).replace_extension(".srdf");
    const Srdf s = load_srdf(srdf_path, &m);
    EXPECT_EQ(s.robot_name, m.name);
    ASSERT_NE(s.find_group("arm"), nullptr) << name;
    ASSERT_EQ(s.end_effectors.size(), 1u) << name;
    EXPECT_TRUE(s.find_state("home", "arm") != nullptr || s.find_state("ready", "arm") != nullptr)
        << name;
    // Every pair of links joined by a joint (through link-less frames) is disabled as Adjacent.
    auto disabled = [&](const std::string& a, const std::string& b) {
      for (const auto& d : s.disabled_collisions) {
        if ((d.link1 == a && d.link2 == b) || (d.link1 == b && d.link2 == a)) return true;
      }
      return false;
    };
    for (const auto& l : m.links) {
      if (l.collision.empty() || l.parent_joint < 0) continue;
      int p = m.joints[l.parent_joint].parent_link;
      while (m.links[p].collision.empty() && m.links[p].parent_joint >= 0) {
        p = m.joints[m.links[p].parent_joint].parent_link;
      }
      EXPECT_TRUE(disabled(l.name, m.links[p].name)) << name << ": " << l.name;
    }
    // Every link has collision geometry except pure frames (flange, TCP).
    for (const auto& l : m.links) {
      if (l.collision.empty()) {
        EXPECT_TRUE(l.name.find("link8") != std::string::npos ||
                    l.name.find("tcp") != std::string::npos || l.name == "tool0")
            << name << ": " << l.name;
      }
    }
    const int arm_dof = static_cast<int>(group_joints(s, m, "arm").size());
    EXPECT_EQ(arm_dof, name == "panda" ? 7 : name == "ur5" ? 6 : 5);
    EXPECT_EQ(s, parse_srdf(write_srdf(s), "back.srdf", &m));
  }
}

// Franka's published modified-DH table (Craig convention), flange included.
Pose panda_dh(const std::vector<double>& q) {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double al[8] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2, 0};
  Pose T = Pose::Identity();
  for (int i = 0; i < 8; ++i) {
    T = T * Eigen::AngleAxisd(al[i], Vec3::UnitX()) * Eigen::Translation3d(a[i], 0, 0) *
        Eigen::AngleAxisd(i < 7 ? q[i] : 0.0, Vec3::UnitZ()) * Eigen::Translation3d(0, 0, d[i]);
  }
  return T;
}

TEST(ShippedRobots, PandaMatchesSharedDescriptionAndDh) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto mine = load_urdf(shipped("panda"));
  const auto ref = load_urdf(pickplan::testing::shared_data() / "robots/panda/panda.urdf");
  ASSERT_EQ(ref.dof(), 7);
  ASSERT_EQ(mine.dof(), 8);  // + the finger
  RobotData dm(mine), dr(ref);
  std::vector<std::string> arm;
  for (int i = 1; i <= 7; ++i) arm.push_back("panda_joint" + std::to_string(i));
  Rng rng(3);
  for (int t = 0; t < 300; ++t) {
    const auto q = random_configuration(mine, rng);
    std::vector<double> q7(7);
    for (int i = 0; i < 7; ++i) q7[i] = q[mine.joints[mine.find_joint(arm[i])].q_index];
    forward_kinematics(mine, dm, q);
    std::vector<double> qr(7);
    for (int i = 0; i < 7; ++i) qr[ref.joints[ref.find_joint(arm[i])].q_index] = q7[i];
    forward_kinematics(ref, dr, qr);
    for (const char* link :
         {"panda_link1", "panda_link2", "panda_link3", "panda_link4", "panda_link5", "panda_link6",
          "panda_link7", "panda_link8", "panda_hand"}) {
      EXPECT_LE(
          pose_distance(dm.link_poses[mine.find_link(link)], dr.link_poses[ref.find_link(link)]),
          1e-9)
          << link;
    }
    EXPECT_LE(pose_distance(dm.link_poses[mine.find_link("panda_link8")], panda_dh(q7)), 1e-12);
  }
  // Known pose: all zero → flange at (0.088, 0, 0.333 + 0.316 + 0.384 - 0.107), pointing down.
  forward_kinematics(mine, dm, std::vector<double>(8, 0.0));
  const Pose f = dm.link_poses[mine.find_link("panda_link8")];
  EXPECT_LE((f.translation() - Vec3(0.088, 0, 0.926)).norm(), 1e-12);
  EXPECT_LE((f.linear() * Vec3::UnitZ() - Vec3(0, 0, -1)).norm(), 1e-12);
  // TCP 103.4 mm past the flange along its z; fingers open symmetrically along the hand's y.
  std::vector<double> q(8, 0.0);
  q[mine.joints[mine.find_joint("panda_finger_joint1")].q_index] = 0.03;
  forward_kinematics(mine, dm, q);
  const Pose tcp = dm.link_poses[mine.find_link("panda_tcp")];
  EXPECT_LE((tcp.translation() - Vec3(0.088, 0, 0.926 - 0.1034)).norm(), 1e-12);
  const Vec3 l = dm.link_poses[mine.find_link("panda_leftfinger")].translation();
  const Vec3 r = dm.link_poses[mine.find_link("panda_rightfinger")].translation();
  EXPECT_NEAR((l - r).norm(), 0.06, 1e-12);
}

// Universal Robots' published standard-DH parameters of the UR5.
Pose ur5_dh(const std::vector<double>& q) {
  const double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double al[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  Pose T = Pose::Identity();
  for (int i = 0; i < 6; ++i) {
    T = T * Eigen::AngleAxisd(q[i], Vec3::UnitZ()) * Eigen::Translation3d(a[i], 0, d[i]) *
        Eigen::AngleAxisd(al[i], Vec3::UnitX());
  }
  return T;
}

TEST(ShippedRobots, Ur5MatchesDh) {
  const auto m = load_urdf(shipped("ur5"));
  ASSERT_EQ(m.dof(), 6);
  RobotData d(m);
  const int tool = m.find_link("tool0");
  Rng rng(5);
  for (int t = 0; t < 300; ++t) {
    const auto q = random_configuration(m, rng);
    forward_kinematics(m, d, q);
    EXPECT_LE(pose_distance(d.link_poses[tool], ur5_dh(q)), 1e-12);
  }
  // Known pose: zero → tool flange at (a2 + a3, -(d4 + d6), d1 - d5).
  forward_kinematics(m, d, std::vector<double>(6, 0.0));
  EXPECT_LE((d.link_poses[tool].translation() - Vec3(-0.81725, -0.19145, -0.005491)).norm(), 1e-12);
}

// The youBot arm in its vertical plane: joint 1 turns the plane, joints 2-4 bend in it,
// joint 5 rolls the gripper about its axis.
Pose youbot_reference(const std::vector<double>& q) {
  const double p2 = q[1], p3 = q[1] + q[2], p4 = q[1] + q[2] + q[3];
  const double L4 = 0.13 + 0.03 + 0.07;  // joint 4 → TCP along the gripper axis
  const double x = 0.033 + 0.155 * std::sin(p2) + 0.135 * std::sin(p3) - 0.002 * std::cos(p4) +
                   L4 * std::sin(p4);
  const double z = 0.019 + 0.155 * std::cos(p2) + 0.135 * std::cos(p3) + 0.002 * std::sin(p4) +
                   L4 * std::cos(p4);
  Pose T = Pose::Identity();
  T.translation() = Vec3(0.024 + std::cos(q[0]) * x, std::sin(q[0]) * x, 0.096 + z);
  T.linear() = (Eigen::AngleAxisd(q[0], Vec3::UnitZ()) * Eigen::AngleAxisd(p4, Vec3::UnitY()) *
                Eigen::AngleAxisd(q[4], Vec3::UnitZ()))
                   .toRotationMatrix();
  return T;
}

TEST(ShippedRobots, YoubotMatchesPlanarKinematics) {
  const auto m = load_urdf(shipped("youbot"));
  ASSERT_EQ(m.dof(), 6);  // 5 arm joints + the gripper
  RobotData d(m);
  const int tcp = m.find_link("gripper_tcp");
  Rng rng(9);
  for (int t = 0; t < 300; ++t) {
    const auto q = random_configuration(m, rng);
    forward_kinematics(m, d, q);
    EXPECT_LE(pose_distance(d.link_poses[tcp], youbot_reference(q)), 1e-12);
  }
  // Known poses: the candle (straight up) and leaning fully forward (joint 2 at +90°).
  forward_kinematics(m, d, std::vector<double>(6, 0.0));
  EXPECT_LE((d.link_poses[tcp].translation() - Vec3(0.055, 0, 0.635)).norm(), 1e-12);
  forward_kinematics(m, d, std::vector<double>{0, kPi / 2, 0, 0, 0, 0});
  EXPECT_LE((d.link_poses[tcp].translation() - Vec3(0.577, 0, 0.117)).norm(), 1e-12);
  // Limits from the published ranges.
  const auto& j3 = m.joints[m.find_joint("arm_joint_3")];
  EXPECT_NEAR(j3.lower, -151 * kPi / 180, 1e-12);
  EXPECT_NEAR(j3.upper, 146 * kPi / 180, 1e-12);
  // The gripper: two fingers, one mimics the other, 11.5 mm stroke each.
  const auto& fl = m.joints[m.find_joint("gripper_finger_joint_l")];
  const auto& fr = m.joints[m.find_joint("gripper_finger_joint_r")];
  EXPECT_NEAR(fl.upper, 0.0115, 1e-12);
  ASSERT_TRUE(fr.mimic.has_value());
  EXPECT_EQ(m.joints[fr.mimic->joint].name, "gripper_finger_joint_l");
}

}  // namespace
}  // namespace pickplan::robot
