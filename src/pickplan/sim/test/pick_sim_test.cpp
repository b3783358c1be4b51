// A pick executed in physics: the shipped Panda with the Franka hand at its flange picks a box
// from a table along IK-computed approach and lift trajectories; the same pick fails as it
// should when the box is too wide for the open fingers (they land on it) or too heavy.
#include "pickplan/sim/pick_sim.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "sim_test_support.hpp"
#include "pickplan/robot/ik.hpp"

namespace pickplan::sim {
namespace {

const std::filesystem::path kPanda =
    std::filesystem::path(PICKPLAN_SOURCE_DIR) / "data/robots/panda/panda.urdf";

struct Setup {
  PickRobot robot;
  std::vector<std::string> arm_joints;
  std::vector<int> arm_q;  ///< q indices of the arm joints
};

Setup panda() {
  Setup s;
  s.robot.arm = robot::load_urdf(kPanda);
  s.robot.flange_link = "panda_link8";
  s.robot.tcp_link = "panda_tcp";
  for (int i = 1; i <= 7; ++i) {
    s.arm_joints.push_back("panda_joint" + std::to_string(i));
    s.arm_q.push_back(s.robot.arm.joints[s.robot.arm.find_joint(s.arm_joints.back())].q_index);
  }
  return s;
}

/// IK for the Panda's TCP at `tcp` (world = base frame), seeded at the ready pose.
std::vector<double> ik(const Setup& s, const Pose& tcp) {
  const auto& K = s.robot.arm;
  std::vector<double> seed(K.dof(), 0.0);
  const double ready[7] = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  for (int i = 0; i < 7; ++i) seed[s.arm_q[i]] = ready[i];
  robot::RobotData data(K);
  robot::IkSettings is;
  is.joints = s.arm_q;
  is.timeout_s = 1.0;
  const auto r = robot::solve_ik(K, data, K.find_link("panda_tcp"), tcp, seed, is);
  EXPECT_EQ(r.status, Status::kOk);
  std::vector<double> q;
  for (int i : s.arm_q) q.push_back(r.solutions.empty() ? r.best.q[i] : r.solutions[0].q[i]);
  return q;
}

/// Joint-space straight line from a to b over `seconds` (21 points).
robot::JointTrajectory line(const Setup& s, const std::vector<double>& a,
                            const std::vector<double>& b, double seconds) {
  robot::JointTrajectory t;
  t.joint_names = s.arm_joints;
  for (int k = 0; k <= 20; ++k) {
    robot::TrajectoryPoint p;
    for (std::size_t j = 0; j < a.size(); ++j) p.positions.push_back(a[j] + (b[j] - a[j]) * k / 20.0);
    p.time_from_start = seconds * k / 20.0;
    t.points.push_back(p);
  }
  return t;
}

struct Scene {
  std::vector<Fixture> fixtures;
  PickRequest request;
};

/// A table top at z = 0 in front of the Panda, the object resting on it at (0.5, 0), and a
/// top-down grasp through its centre closing along y.
Scene table_pick(const Setup& s, double object_height, double tcp_height) {
  Scene sc;
  Fixture table;
  table.name = "table";
  table.size = Vec3(0.6, 0.8, 0.05);
  table.pose.translation() = Vec3(0.55, 0, -0.025);
  table.support = true;
  sc.fixtures.push_back(table);
  sc.request.object_pose.translation() = Vec3(0.5, 0, 0.5 * object_height);
  Pose grasp = Pose::Identity();
  grasp.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  grasp.translation() = Vec3(0.5, 0, tcp_height);
  Pose pre = grasp;
  pre.translation().z() += 0.12;
  const auto q_grasp = ik(s, grasp);
  const auto q_pre = ik(s, pre);
  sc.request.approach = line(s, q_pre, q_grasp, 1.5);
  sc.request.lift = line(s, q_grasp, q_pre, 1.0);
  return sc;
}

TEST(PickSim, PandaPicksABoxFromTheTable) {
  const auto s = panda();
  const auto hand = hand::load_hand_by_name("franka_hand");
  auto sc = table_pick(s, 0.05, 0.035);
  sc.request.preshape_q = hand.preshape("open");
  PickSimulator sim(hand, s.robot, testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3), sc.fixtures);
  const auto r = sim.simulate(sc.request);
  EXPECT_TRUE(r.success) << r.failed_phase << ": " << r.reason;
  EXPECT_EQ(r.fingers_gripping, 2);
  EXPECT_LT(r.disturbance, 0.005);
  EXPECT_NEAR(r.hand_rise, 0.12, 0.01);
  EXPECT_GT(r.rise, 0.1);
  EXPECT_LT(r.tracking_error, 0.05);
}

TEST(PickSim, FingersLandingOnATooWideBoxPushIt) {
  const auto s = panda();
  const auto hand = hand::load_hand_by_name("franka_hand");
  auto sc = table_pick(s, 0.05, 0.035);
  sc.request.preshape_q = hand.preshape("open");
  PickSimulator sim(hand, s.robot, testing::box_object(Vec3(0.05, 0.10, 0.05), 0.3), sc.fixtures);
  const auto r = sim.simulate(sc.request);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failed_phase, "approach") << r.reason;
}

TEST(PickSim, TooHeavyABoxStaysOnTheTable) {
  const auto s = panda();
  const auto hand = hand::load_hand_by_name("franka_hand");
  auto sc = table_pick(s, 0.05, 0.035);
  sc.request.preshape_q = hand.preshape("open");
  PickSimulator sim(hand, s.robot, testing::box_object(Vec3(0.05, 0.04, 0.05), 15.0), sc.fixtures);
  const auto r = sim.simulate(sc.request);
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.failed_phase == "lift" || r.failed_phase == "hold") << r.failed_phase;
}

// The part asleep during the approach (the default) and simulated throughout judge alike: a
// box held, a box too wide that the fingers land on and push (it wakes when touched), a box
// too heavy to lift.
TEST(PickSim, ASleepingPartJudgesAsOneSimulatedThroughout) {
  const auto s = panda();
  const auto hand = hand::load_hand_by_name("franka_hand");
  auto sc = table_pick(s, 0.05, 0.035);
  sc.request.preshape_q = hand.preshape("open");
  struct Case {
    Vec3 size;
    double mass;
  };
  for (const Case& c : {Case{Vec3(0.05, 0.04, 0.05), 0.3}, Case{Vec3(0.05, 0.10, 0.05), 0.3},
                        Case{Vec3(0.05, 0.04, 0.05), 15.0}}) {
    SimSettings awake;
    awake.sleep_resting_object = false;
    PickSimulator asleep_sim(hand, s.robot, testing::box_object(c.size, c.mass), sc.fixtures);
    PickSimulator awake_sim(hand, s.robot, testing::box_object(c.size, c.mass), sc.fixtures, awake);
    const auto a = asleep_sim.simulate(sc.request);
    const auto b = awake_sim.simulate(sc.request);
    const std::string what = "box " + std::to_string(c.size.y()) + " m wide, " +
                             std::to_string(c.mass) + " kg";
    EXPECT_EQ(a.success, b.success) << what;
    EXPECT_EQ(a.failed_phase, b.failed_phase) << what << ": " << a.reason << " / " << b.reason;
    EXPECT_EQ(a.fingers_gripping, b.fingers_gripping) << what;
    EXPECT_NEAR(a.rise, b.rise, 2e-3) << what;
    EXPECT_NEAR(a.disturbance, b.disturbance, 2e-3) << what;
  }
}

TEST(PickSim, RefusesBadInput) {
  auto s = panda();
  const auto hand = hand::load_hand_by_name("franka_hand");
  s.robot.flange_link = "no_such_link";
  EXPECT_THROW(PickSimulator(hand, s.robot, testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3), {}), InputError);
  s.robot.flange_link = "panda_link8";
  PickSimulator sim(hand, s.robot, testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3), {});
  PickRequest bad;
  bad.preshape_q = hand.preshape("open");
  EXPECT_THROW(sim.simulate(bad), InputError);  // empty trajectories
  bad.approach.joint_names = {"nope"};
  bad.approach.points.resize(1);
  bad.approach.points[0].positions = {0};
  bad.lift = bad.approach;
  EXPECT_THROW(sim.simulate(bad), InputError);
}

}  // namespace
}  // namespace pickplan::sim
