#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/robot/robot_model.hpp"
#include "test_support.hpp"

namespace pickplan::robot {
namespace {

constexpr double kPi = std::numbers::pi;

// Published Franka Panda kinematics (modified DH, Craig): a_{i-1}, d_i, alpha_{i-1}.
Pose panda_dh_flange(const std::vector<double>& q) {
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double al[8] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2, 0};
  Pose T = Pose::Identity();
  for (int i = 0; i < 8; ++i) {
    const double th = i < 7 ? q[i] : 0.0;
    T = T * Eigen::AngleAxisd(al[i], Vec3::UnitX()) * Eigen::Translation3d(a[i], 0, 0) *
        Eigen::AngleAxisd(th, Vec3::UnitZ()) * Eigen::Translation3d(0, 0, d[i]);
  }
  return T;
}

RobotModel panda() {
  return load_urdf(pickplan::testing::shared_data() / "robots/panda/panda.urdf");
}

TEST(Urdf, PandaLoads) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = panda();
  EXPECT_EQ(m.name, "panda");
  EXPECT_EQ(m.dof(), 7);
  EXPECT_GE(m.links.size(), 11u);
  EXPECT_EQ(m.links[m.root_link].name, "panda_link0");
  const int j1 = m.find_joint("panda_joint1");
  ASSERT_GE(j1, 0);
  EXPECT_NEAR(m.joints[j1].lower, -2.9671, 1e-12);  // <limit>, not the soft limit
  EXPECT_NEAR(m.joints[j1].upper, 2.9671, 1e-12);
  EXPECT_GT(m.joints[j1].velocity, 0);
  for (const auto& l : m.links) {
    for (const auto& g : l.collision) {
      if (g.kind == Geometry::Kind::kMesh) {
        EXPECT_TRUE(std::filesystem::exists(g.mesh)) << g.mesh;
      }
    }
  }
}

TEST(Kinematics, PandaMatchesPublishedDh) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = panda();
  RobotData d(m);
  Rng rng(1);
  const int link8 = m.find_link("panda_link8");
  ASSERT_GE(link8, 0);
  for (int t = 0; t < 200; ++t) {
    std::vector<double> q(7);
    for (int i = 0; i < 7; ++i) {
      const auto& J = m.joints[m.q_joints[i]];
      q[i] = rng.uniform(J.lower, J.upper);
    }
    forward_kinematics(m, d, q);
    const Pose ref = panda_dh_flange(q);
    // The URDF writes π/2 as 1.57079632679 (error 5e-12): agreement to 1e-10.
    EXPECT_LT((d.link_poses[link8].translation() - ref.translation()).norm(), 1e-10);
    EXPECT_LT((d.link_poses[link8].linear() - ref.linear()).norm(), 1e-10);
  }
  // Known pose: all zeros → flange at (0.088, 0, 0.926), pointing down.
  std::vector<double> zero(7, 0.0);
  forward_kinematics(m, d, zero);
  EXPECT_LT((d.link_poses[link8].translation() - Vec3(0.088, 0, 0.926)).norm(), 1e-10);
  EXPECT_NEAR(d.link_poses[link8].linear()(2, 2), -1.0, 1e-10);
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = panda();
  RobotData d(m), d2(m);
  Rng rng(2);
  const int link = m.find_link("panda_link8");
  const Vec3 pt(0.01, -0.02, 0.1);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  for (int t = 0; t < 50; ++t) {
    std::vector<double> q(7);
    for (auto& x : q) x = rng.uniform(-1.5, 1.5);
    forward_kinematics(m, d, q);
    jacobian(m, d, link, pt, J);
    const double h = 1e-6;
    for (int i = 0; i < 7; ++i) {
      std::vector<double> qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      forward_kinematics(m, d2, qp);
      const Pose Tp = d2.link_poses[link];
      forward_kinematics(m, d2, qm);
      const Pose Tm = d2.link_poses[link];
      const Vec3 v = (Tp * pt - Tm * pt) / (2 * h);
      const Eigen::AngleAxisd dR(Tp.linear() * Tm.linear().transpose());
      const Vec3 w = dR.axis() * dR.angle() / (2 * h);
      EXPECT_LT((J.block<3, 1>(0, i) - v).norm(), 1e-7) << "joint " << i;
      EXPECT_LT((J.block<3, 1>(3, i) - w).norm(), 1e-7) << "joint " << i;
    }
  }
}

constexpr const char* kGripper = R"(<robot name="g">
  <link name="palm"><collision><geometry><box size="0.1 0.02 0.04"/></geometry></collision></link>
  <link name="left"/><link name="right"/>
  <joint name="left_joint" type="prismatic"><parent link="palm"/><child link="left"/>
    <origin xyz="0 0.01 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" velocity="0.1" effort="20"/></joint>
  <joint name="right_joint" type="prismatic"><parent link="palm"/><child link="right"/>
    <origin xyz="0 -0.01 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" velocity="0.1" effort="20"/>
    <mimic joint="left_joint" multiplier="1" offset="0"/></joint>
</robot>)";

TEST(Urdf, MimicJointsFollowAndShareAJacobianColumn) {
  const auto m = parse_urdf(kGripper, "g.urdf", ".");
  EXPECT_EQ(m.dof(), 1);
  RobotData d(m);
  const std::vector<double> q = {0.03};
  forward_kinematics(m, d, q);
  EXPECT_NEAR(d.link_poses[m.find_link("left")].translation().y(), 0.04, 1e-15);
  EXPECT_NEAR(d.link_poses[m.find_link("right")].translation().y(), -0.04, 1e-15);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  jacobian(m, d, m.find_link("right"), Vec3::Zero(), J);
  EXPECT_NEAR(J(1, 0), -1.0, 1e-15);
}

// A mimic of a mimic: the driver composes the chain (value = 0.5 · (2 q + 0.1) − 0.2), forward
// kinematics and the Jacobian follow it to the independent joint (checked by finite differences).
TEST(Kinematics, MimicChainsResolveToTheirIndependentJoint) {
  const auto m = parse_urdf(R"(<robot name="c">
    <link name="base"/><link name="a"/><link name="b"/><link name="c"/>
    <joint name="q" type="revolute"><parent link="base"/><child link="a"/>
      <axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="1" effort="1"/></joint>
    <joint name="m1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/>
      <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/>
      <mimic joint="q" multiplier="2" offset="0.1"/></joint>
    <joint name="m2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.1 0 0"/>
      <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/>
      <mimic joint="m1" multiplier="0.5" offset="-0.2"/></joint>
  </robot>)",
                            "c.urdf", ".");
  ASSERT_EQ(m.dof(), 1);
  const int m1 = m.find_joint("m1"), m2 = m.find_joint("m2");
  const JointDriver d1 = m.driver(m1), d2 = m.driver(m2);
  EXPECT_EQ(d1.q, 0);
  EXPECT_EQ(d1.gain, 2.0);
  EXPECT_EQ(d1.offset, 0.1);
  EXPECT_EQ(d2.q, 0);
  EXPECT_DOUBLE_EQ(d2.gain, 1.0);
  EXPECT_DOUBLE_EQ(d2.offset, 0.5 * 0.1 - 0.2);
  const std::vector<double> q = {0.3};
  EXPECT_DOUBLE_EQ(m.joint_value(m2, q), 0.5 * (2 * 0.3 + 0.1) - 0.2);
  RobotData d(m);
  forward_kinematics(m, d, q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  const Vec3 pt(0.05, 0.02, 0);
  const int tip = m.find_link("c");
  jacobian(m, d, tip, pt, J);
  const double h = 1e-6;
  RobotData dp(m), dm(m);
  forward_kinematics(m, dp, std::vector<double>{q[0] + h});
  forward_kinematics(m, dm, std::vector<double>{q[0] - h});
  const Vec3 v = (dp.link_poses[tip] * pt - dm.link_poses[tip] * pt) / (2 * h);
  EXPECT_LT((J.block<3, 1>(0, 0) - v).norm(), 1e-7);
  EXPECT_NEAR(J(5, 0), 1 + 2 + 1, 1e-12);  // the angular rate: q, then 2 q, then q
  // The walk to the root, nearest joint first.
  std::vector<std::string> names;
  for (const int j : joints_to_root(m, tip)) names.push_back(m.joints[j].name);
  EXPECT_EQ(names, (std::vector<std::string>{"m2", "m1", "q"}));
  const auto from_root = joints_to_root(m, m.find_link("base"));
  EXPECT_FALSE(from_root.begin() != from_root.end());  // nothing above the root
}

// The chain walk: a finger two joints below the palm, which hangs below a base.
TEST(Kinematics, JointPathRunsFromTheAncestorDownToTheLink) {
  const auto m = parse_urdf(R"(<robot name="h">
    <link name="base"/><link name="palm"/><link name="proximal"/><link name="distal"/>
    <link name="other"/>
    <joint name="mount" type="fixed"><parent link="base"/><child link="palm"/></joint>
    <joint name="j1" type="revolute"><parent link="palm"/><child link="proximal"/>
      <axis xyz="1 0 0"/><limit lower="0" upper="1" velocity="1" effort="1"/></joint>
    <joint name="j2" type="revolute"><parent link="proximal"/><child link="distal"/>
      <axis xyz="1 0 0"/><limit lower="0" upper="1" velocity="1" effort="1"/></joint>
    <joint name="side" type="fixed"><parent link="base"/><child link="other"/></joint>
  </robot>)",
                            "h.urdf", ".");
  const int base = m.find_link("base"), palm = m.find_link("palm"),
            distal = m.find_link("distal"), other = m.find_link("other");
  std::vector<int> path = {42};
  ASSERT_TRUE(joint_path(m, palm, distal, path));
  ASSERT_EQ(path.size(), 2u);
  EXPECT_EQ(m.joints[path[0]].name, "j1");
  EXPECT_EQ(m.joints[path[1]].name, "j2");
  ASSERT_TRUE(joint_path(m, -1, distal, path));  // from the root
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(m.joints[path[0]].name, "mount");
  EXPECT_TRUE(joint_path(m, base, distal, path));
  EXPECT_EQ(path.size(), 3u);
  EXPECT_FALSE(joint_path(m, palm, other, path));  // not below the palm
  EXPECT_FALSE(joint_path(m, palm, palm, path));   // not its own ancestor
  EXPECT_FALSE(joint_path(m, distal, palm, path)); // below, not above
  EXPECT_TRUE(joint_path(m, -1, base, path));      // the root: an empty path
  EXPECT_TRUE(path.empty());
}

std::string error_of(const std::string& xml, bool require_meshes = true) {
  UrdfLoadSettings s;
  s.require_meshes = require_meshes;
  try {
    parse_urdf(xml, "bad.urdf", "/nonexistent", s);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Urdf, BadInputGivesClearErrors) {
  const std::string head = R"(<robot name="r"><link name="a"/><link name="b"/>)";
  auto expect = [](const std::string& msg, const std::string& part) {
    EXPECT_NE(msg.find(part), std::string::npos) << "got: " << msg;
    EXPECT_EQ(msg.rfind("bad.urdf", 0), 0u) << msg;
  };
  expect(
      error_of(
          head +
          R"(<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>)"),
      "type 'floating'");
  expect(
      error_of(
          head +
          R"(<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 nan 0"/></joint></robot>)"),
      "not finite");
  expect(error_of(
             head +
             R"(<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>)"
             R"(<joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint></robot>)"),
         "cycle");
  expect(
      error_of(
          head +
          R"(<joint name="j" type="fixed"><parent link="a"/><child link="zz"/></joint></robot>)"),
      "'zz', which does not exist");
  expect(error_of(head + "</robot>"), "root links");
  expect(
      error_of(
          head +
          R"(<joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit lower="1" upper="0"/></joint></robot>)"),
      "above upper limit");
  expect(
      error_of(
          head +
          R"(<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>)"),
      "has no <limit>");
  expect(
      error_of(
          head +
          R"(<joint name="j" type="continuous"><parent link="a"/><child link="b"/><mimic joint="q"/></joint></robot>)"),
      "mimics 'q'");
  expect(
      error_of(
          R"(<robot name="r"><link name="a"><collision><geometry><mesh filename="package://x/m.stl"/></geometry></collision></link></robot>)"),
      "not found");
  EXPECT_EQ(
      error_of(
          R"(<robot name="r"><link name="a"><collision><geometry><mesh filename="package://x/m.stl"/></geometry></collision></link></robot>)",
          false),
      "");
  expect(error_of("<robot><link name='a'>"), "malformed XML");
  EXPECT_THROW(load_urdf("/nonexistent/robot.urdf"), InputError);
}

}  // namespace
}  // namespace pickplan::robot

namespace pickplan::robot {
namespace {

TEST(Urdf, EverySharedRobotLoads) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  int n = 0;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(pickplan::testing::shared_data() / "robots")) {
    if (e.path().extension() != ".urdf") continue;
    SCOPED_TRACE(e.path().string());
    const auto m = load_urdf(e.path());
    EXPECT_GT(m.links.size(), 1u);
    if (e.path().filename() != "ground.urdf") {  // arms; the ground is static
      EXPECT_GE(m.dof(), 5);
    }
    RobotData d(m);
    std::vector<double> q(m.dof(), 0.1);
    forward_kinematics(m, d, q);
    for (const auto& p : d.link_poses) EXPECT_TRUE(p.matrix().allFinite());
    ++n;
  }
  EXPECT_GE(n, 6);
}

}  // namespace
}  // namespace pickplan::robot
