// IK beyond the 6-DoF default: a 5-DoF arm (youBot) with residuals and "unreachable",
// weighted pose components, group joints, and the PR2-style free angle on the Panda.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "pickplan/core/rng.hpp"
#include "pickplan/robot/ik.hpp"
#include "pickplan/robot/srdf.hpp"

namespace pickplan::robot {
namespace {

namespace fs = std::filesystem;

struct Shipped {
  RobotModel model;
  Srdf srdf;
  std::vector<int> arm;  // q indices of the "arm" group
};

Shipped shipped(const std::string& name) {
  const fs::path dir = fs::path(PICKPLAN_SOURCE_DIR) / "data/robots" / name;
  Shipped s;
  s.model = load_urdf(dir / (name + ".urdf"));
  s.srdf = load_srdf(dir / (name + ".srdf"), &s.model);
  for (int j : group_joints(s.srdf, s.model, "arm")) s.arm.push_back(s.model.joints[j].q_index);
  return s;
}

int env_count(const char* var, int fallback) {
  const char* e = std::getenv(var);
  return e ? std::atoi(e) : fallback;
}

double rotation_angle(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle();
}

TEST(IkOptions, YoubotReachablePosesSolve) {
  const auto yb = shipped("youbot");
  const auto& m = yb.model;
  ASSERT_EQ(yb.arm.size(), 5u);
  RobotData d(m);
  const int tcp = m.find_link("gripper_tcp");
  Rng rng(21);
  const int poses = env_count("PICKPLAN_IK_TEST_POSES", 10000) / 10;
  int solved = 0;
  for (int t = 0; t < poses; ++t) {
    const auto qt = random_configuration(m, rng);
    forward_kinematics(m, d, qt);
    const Pose target = d.link_poses[tcp];
    IkSettings s;
    s.joints = yb.arm;
    s.seed = static_cast<std::uint64_t>(t);
    s.timeout_s = 60;
    const auto seed = random_configuration(m, rng);
    const auto r = solve_ik(m, d, tcp, target, seed, s);
    if (r.status != Status::kOk) continue;
    ++solved;
    EXPECT_FALSE(r.unreachable);
    forward_kinematics(m, d, r.solutions[0].q);
    EXPECT_LE((d.link_poses[tcp].translation() - target.translation()).norm(), 1e-4);
    EXPECT_LE(rotation_angle(d.link_poses[tcp], target), 1e-3);
    // The gripper joint is not in the group: it keeps the seed's value.
    const int grip = m.joints[m.find_joint("gripper_finger_joint_l")].q_index;
    EXPECT_EQ(r.solutions[0].q[grip], seed[grip]);
  }
  std::printf("youbot: %d/%d reachable poses solved\n", solved, poses);
  EXPECT_GE(solved, poses * 99 / 100);
}

TEST(IkOptions, YoubotUnreachableOrientationReportsResidual) {
  const auto yb = shipped("youbot");
  const auto& m = yb.model;
  RobotData d(m);
  const int tcp = m.find_link("gripper_tcp");
  const int j1 = m.find_link("arm_link_1");
  Rng rng(22);
  const int poses = std::max(20, env_count("PICKPLAN_IK_TEST_POSES", 10000) / 100);
  for (int t = 0; t < poses; ++t) {
    auto qt = random_configuration(m, rng);
    forward_kinematics(m, d, qt);
    const Pose reach = d.link_poses[tcp];
    // Tilt the gripper axis out of the arm's vertical plane (normal: joint 2's axis, the y of
    // arm_link_1): a 5-DoF youBot can put its tool axis only inside that plane.
    const Vec3 normal = d.link_poses[j1].linear() * Vec3::UnitY();
    const Vec3 z = reach.linear() * Vec3::UnitZ();
    const Vec3 tilt_axis = normal.cross(z);
    if (tilt_axis.norm() < 0.3) continue;  // tool axis nearly along the normal: skip
    Pose target = reach;
    target.linear() = Eigen::AngleAxisd(0.4, tilt_axis.normalized()) * reach.linear();
    // Keep the target point off joint 1's axis (where every vertical plane passes).
    const Vec3 axis1_to_p = target.translation() - d.link_poses[j1].translation();
    if (Vec3(axis1_to_p.x(), axis1_to_p.y(), 0).norm() < 0.1) continue;
    IkSettings s;
    s.joints = yb.arm;
    s.seed = static_cast<std::uint64_t>(t);
    s.max_attempts = 10;
    s.timeout_s = 60;  // not the limit: the verdict must not depend on the machine
    const auto r = solve_ik(m, d, tcp, target, qt, s);
    EXPECT_EQ(r.status, Status::kNoResult) << t;
    EXPECT_TRUE(r.unreachable) << t;
    EXPECT_TRUE(r.solutions.empty());
    ASSERT_EQ(r.best.q.size(), static_cast<std::size_t>(m.dof()));
    EXPECT_GT(r.best.residual, 1e-3);
    EXPECT_GT(std::max(r.best.orientation_error, r.best.position_error / 0.2), 1e-3);
    // The residual is the honest one: FK of best.q is that far from the target.
    forward_kinematics(m, d, r.best.q);
    EXPECT_NEAR((d.link_poses[tcp].translation() - target.translation()).norm(),
                r.best.position_error, 1e-9);
    EXPECT_NEAR(rotation_angle(d.link_poses[tcp], target), r.best.orientation_error, 1e-9);
    // It is no worse than the reachable pose the target was made from.
    const double reach_cost = std::pow(0.2 * 0.4, 2);
    EXPECT_LE(r.best.residual * r.best.residual, reach_cost + 1e-9);
    // Position alone is reachable: weights (1, 1, 1, 0, 0, 0) solve it.
    s.weights = {1, 1, 1, 0, 0, 0};
    const auto rp = solve_ik(m, d, tcp, target, qt, s);
    EXPECT_EQ(rp.status, Status::kOk) << t;
    EXPECT_FALSE(rp.unreachable);
  }
}

TEST(IkOptions, WeightsFreeTheRollAboutTheToolAxis) {
  const auto pd = shipped("panda");
  const auto& m = pd.model;
  RobotData d(m);
  const int tcp = m.find_link("panda_tcp");
  Rng rng(23);
  for (int t = 0; t < 50; ++t) {
    const auto qt = random_configuration(m, rng);
    forward_kinematics(m, d, qt);
    Pose target = d.link_poses[tcp];
    target.linear() = target.linear() * Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix();
    IkSettings s;
    s.joints = pd.arm;
    s.weights = {1, 1, 1, 1, 1, 0};  // any roll about the target's z
    s.seed = static_cast<std::uint64_t>(t);
    s.timeout_s = 60;
    const auto r = solve_ik(m, d, tcp, target, qt, s);
    ASSERT_EQ(r.status, Status::kOk) << t;
    forward_kinematics(m, d, r.solutions[0].q);
    const Pose got = d.link_poses[tcp];
    EXPECT_LE((got.translation() - target.translation()).norm(), 1e-4);
    EXPECT_LE((got.linear().col(2) - target.linear().col(2)).norm(), 2e-3);
    // The seed itself solves it (the roll is free), so the answer is the seed.
    EXPECT_LT(r.solutions[0].distance_to_seed, 1e-6);
  }
}

void check_free_angle(int free_joint) {
  const auto pd = shipped("panda");
  const auto& m = pd.model;
  RobotData d(m);
  const int flange = m.find_link("panda_link8");
  Rng rng(24 + free_joint);
  const int poses = std::max(10, env_count("PICKPLAN_IK_TEST_POSES", 10000) / 100);
  int solved = 0;
  for (int t = 0; t < poses; ++t) {
    const auto qt = random_configuration(m, rng);
    forward_kinematics(m, d, qt);
    const Pose target = d.link_poses[flange];
    const auto seed = random_configuration(m, rng);
    IkSettings s;
    s.joints = pd.arm;
    s.free_joint = free_joint;
    s.seed = static_cast<std::uint64_t>(t);
    s.timeout_s = 60;  // not the limit: the result must not depend on the machine
    const auto r = solve_ik(m, d, flange, target, seed, s);
    EXPECT_GE(r.free_values, 1);
    if (r.status != Status::kOk) continue;
    ++solved;
    const auto& q = r.solutions[0].q;
    forward_kinematics(m, d, q);
    EXPECT_LE((d.link_poses[flange].translation() - target.translation()).norm(), 1e-4);
    EXPECT_LE(rotation_angle(d.link_poses[flange], target), 1e-3);
    // The free joint sits on the grid seed value + k · step (clamped into its limits).
    const auto& fj = m.joints[m.q_joints[free_joint]];
    const double v0 = std::clamp(seed[free_joint], fj.lower, fj.upper);
    const double k = (q[free_joint] - v0) / s.free_joint_step;
    const bool at_limit = q[free_joint] == fj.lower || q[free_joint] == fj.upper;
    EXPECT_TRUE(at_limit || std::abs(k - std::round(k)) < 1e-9) << k;
  }
  std::printf("panda, joint %d free: %d/%d solved\n", free_joint + 1, solved, poses);
  EXPECT_GE(solved, poses * 95 / 100);
}

TEST(IkOptions, PandaFreeAngleJoint3) { check_free_angle(2); }
TEST(IkOptions, PandaFreeAngleJoint7) { check_free_angle(6); }

TEST(IkOptions, FreeAngleSolutionsDistinctRankedAndSeeded) {
  const auto pd = shipped("panda");
  const auto& m = pd.model;
  RobotData d(m);
  const int flange = m.find_link("panda_link8");
  std::vector<double> q = {0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6, 0.02};
  forward_kinematics(m, d, q);
  const Pose target = d.link_poses[flange];
  IkSettings s;
  s.joints = pd.arm;
  s.free_joint = 2;
  s.max_solutions = 5;
  s.timeout_s = 60;
  s.seed = 5;
  const auto r = solve_ik(m, d, flange, target, q, s);
  ASSERT_EQ(r.status, Status::kOk);
  ASSERT_EQ(r.solutions.size(), 5u);
  EXPECT_LT(r.solutions[0].distance_to_seed, 1e-3);  // the seed's own free value solves it
  for (std::size_t i = 0; i < r.solutions.size(); ++i) {
    if (i > 0) {
      EXPECT_GE(r.solutions[i].distance_to_seed, r.solutions[i - 1].distance_to_seed);
    }
    for (std::size_t k = 0; k < i; ++k) {
      double d2 = 0;
      for (int j = 0; j < m.dof(); ++j) {
        d2 += std::pow(r.solutions[i].q[j] - r.solutions[k].q[j], 2);
      }
      EXPECT_GE(std::sqrt(d2), s.distinct_distance);
    }
    // The free joint takes different grid values: distinct solutions of the 6-DoF rest.
    EXPECT_EQ(r.solutions[i].q[7], 0.02);  // the finger is not in the group
  }
  const auto r2 = solve_ik(m, d, flange, target, q, s);
  ASSERT_EQ(r2.solutions.size(), r.solutions.size());
  for (std::size_t i = 0; i < r.solutions.size(); ++i)
    EXPECT_EQ(r2.solutions[i].q, r.solutions[i].q);
  // Bad options are InputErrors.
  s.free_joint = 7;  // the finger: not in the group
  EXPECT_THROW(solve_ik(m, d, flange, target, q, s), InputError);
  s.free_joint = 2;
  s.free_joint_step = 0;
  EXPECT_THROW(solve_ik(m, d, flange, target, q, s), InputError);
  s.free_joint_step = 0.1;
  s.joints = {0, 99};
  EXPECT_THROW(solve_ik(m, d, flange, target, q, s), InputError);
  s.joints = pd.arm;
  s.weights[3] = -1;
  EXPECT_THROW(solve_ik(m, d, flange, target, q, s), InputError);
}

}  // namespace
}  // namespace pickplan::robot
