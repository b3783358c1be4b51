#include "pickplan/robot/analytic_ik.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "pickplan/core/rng.hpp"

namespace pickplan::robot {
namespace {

namespace fs = std::filesystem;

RobotModel shipped(const std::string& name) {
  return load_urdf(fs::path(PICKPLAN_SOURCE_DIR) / "data/robots" / name / (name + ".urdf"));
}

double pose_error(const RobotModel& m, RobotData& d, int tip, std::span<const double> q,
                  const Pose& target) {
  forward_kinematics(m, d, q);
  const Pose& got = d.link_poses[tip];
  return (got.translation() - target.translation()).norm() +
         Eigen::AngleAxisd(got.linear().transpose() * target.linear()).angle();
}

double angle_distance(double a, double b) {
  const double d = std::remainder(a - b, 2 * std::numbers::pi);
  return std::abs(d);
}

struct Stats {
  int poses = 0, found_original = 0, solutions = 0;
  double median_us = 0;
};

// FK of random in-limit configurations; every returned solution reaches the pose (checked
// with the model's own forward kinematics), lies within the limits, and one of them is the
// configuration the pose came from (up to 2π).
Stats check_random_poses(const RobotModel& m, int tip, int poses, std::uint64_t seed) {
  const auto ik = AnalyticIk::make(m, tip);
  EXPECT_TRUE(ik.has_value());
  Stats st;
  if (!ik) return st;
  RobotData d(m);
  Rng rng(seed);
  std::vector<double> out(AnalyticIk::kMaxSolutions * m.dof());
  std::vector<double> times;
  for (int t = 0; t < poses; ++t) {
    const auto qt = random_configuration(m, rng);
    forward_kinematics(m, d, qt);
    const Pose target = d.link_poses[tip];
    const auto seed_q = random_configuration(m, rng);
    const auto t0 = std::chrono::steady_clock::now();
    const int n = ik->solve(target, seed_q, out);
    times.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    ++st.poses;
    st.solutions += n;
    bool original = false;
    for (int k = 0; k < n; ++k) {
      std::span<const double> q(out.data() + k * m.dof(), m.dof());
      EXPECT_LT(pose_error(m, d, tip, q, target), 1e-6) << "pose " << t << " solution " << k;
      for (int i = 0; i < m.dof(); ++i) {
        const auto& J = m.joints[m.q_joints[i]];
        if (J.has_position_limits) {
          EXPECT_GE(q[i], J.lower - 1e-12);
          EXPECT_LE(q[i], J.upper + 1e-12);
        }
      }
      bool same = true;
      for (int j : ik->joints()) same = same && angle_distance(q[j], qt[j]) < 1e-6;
      original = original || same;
    }
    st.found_original += original;
  }
  std::sort(times.begin(), times.end());
  st.median_us = times[times.size() / 2];
  return st;
}

TEST(AnalyticIk, Ur5EveryPoseSolvedAndItsConfigurationAmongTheSolutions) {
  const auto m = shipped("ur5");
  const int tip = m.find_link("tool0");
  ASSERT_GE(tip, 0);
  const Stats st = check_random_poses(m, tip, 2000, 3);
  std::printf("UR5: %d poses, %d with their configuration found, %.2f solutions per pose, "
              "median %.2f us\n",
              st.poses, st.found_original, double(st.solutions) / st.poses, st.median_us);
  EXPECT_GE(st.found_original, st.poses - 2);  // singular poses may lose a branch
  EXPECT_GE(st.solutions, 7 * st.poses);       // all eight branches, almost always
}

TEST(AnalyticIk, TipOffsetIsHonoured) {
  const auto m = shipped("ur5");
  const int tip = m.find_link("tool0");
  Pose offset = Pose::Identity();
  offset.translation() = Vec3(0.01, -0.02, 0.15);
  offset.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const auto ik = AnalyticIk::make(m, tip, offset);
  ASSERT_TRUE(ik);
  RobotData d(m);
  Rng rng(11);
  std::vector<double> out(AnalyticIk::kMaxSolutions * m.dof());
  for (int t = 0; t < 200; ++t) {
    const auto qt = random_configuration(m, rng);
    forward_kinematics(m, d, qt);
    const Pose target = d.link_poses[tip] * offset;
    const int n = ik->solve(target, qt, out);
    ASSERT_GE(n, 1);
    // Seeded at the original configuration: it comes back with its own angles.
    bool exact = false;
    for (int k = 0; k < n; ++k) {
      forward_kinematics(m, d, std::span<const double>(out.data() + k * m.dof(), m.dof()));
      const Pose got = d.link_poses[tip] * offset;
      EXPECT_LT((got.translation() - target.translation()).norm(), 1e-6);
      double e = 0;
      for (int i = 0; i < m.dof(); ++i) e = std::max(e, std::abs(out[k * m.dof() + i] - qt[i]));
      exact = exact || e < 1e-6;
    }
    EXPECT_TRUE(exact) << "pose " << t;
  }
}

// A UR-like arm written with other conventions: a rotated base, joint axes pointing against
// each other, other link lengths, a fixed joint in the middle of the chain.
std::string ur_like_urdf(Rng& rng) {
  auto u = [&](double a, double b) { return rng.uniform(a, b); };
  std::ostringstream x;
  x << "<robot name='urlike'>";
  for (int i = 0; i <= 8; ++i) x << "<link name='l" << i << "'/>";
  auto joint = [&](int i, const char* type, const std::string& xyz, const std::string& rpy,
                   const std::string& axis) {
    x << "<joint name='j" << i << "' type='" << type << "'><parent link='l" << i
      << "'/><child link='l" << i + 1 << "'/><origin xyz='" << xyz << "' rpy='" << rpy
      << "'/><axis xyz='" << axis << "'/>";
    if (std::string(type) == "revolute") x << "<limit lower='-6.283' upper='6.283' effort='1' velocity='1'/>";
    x << "</joint>";
  };
  std::ostringstream base_rpy;
  base_rpy << u(-1, 1) << " " << u(-1, 1) << " " << u(-3, 3);
  const double sgn3 = rng.uniform(0, 1) < 0.5 ? -1 : 1, sgn4 = rng.uniform(0, 1) < 0.5 ? -1 : 1;
  auto s = [](double v) { return std::to_string(v); };
  joint(0, "fixed", s(u(-0.1, 0.1)) + " " + s(u(-0.1, 0.1)) + " 0.05", base_rpy.str(), "0 0 1");
  joint(1, "revolute", "0 0 " + s(u(0.05, 0.2)), "0 0 0", "0 0 1");
  joint(2, "revolute", "0 " + s(u(-0.05, 0.05)) + " " + s(u(0.02, 0.1)), "1.5707963267948966 0 0", "0 0 1");
  joint(3, "revolute", s(-u(0.2, 0.5)) + " 0 " + s(u(-0.05, 0.05)), "0 0 0", "0 0 " + s(sgn3));
  joint(4, "fixed", s(u(-0.1, -0.01)) + " 0 0", "0 0 " + s(u(-1, 1)), "0 0 1");
  joint(5, "revolute", s(-u(0.1, 0.4)) + " 0 " + s(u(0.05, 0.15)), "0 0 0", "0 0 " + s(sgn4));
  joint(6, "revolute", "0 0 " + s(u(0.05, 0.15)), "1.5707963267948966 0 0", "0 0 1");
  joint(7, "revolute", "0 0 " + s(u(0.05, 0.12)), "-1.5707963267948966 0 " + s(u(-2, 2)), "0 0 -1");
  x << "</robot>";
  return x.str();
}

TEST(AnalyticIk, UrLikeArmsFromTheirGeometryAlone) {
  Rng rng(5);
  for (int a = 0; a < 20; ++a) {
    const std::string xml = ur_like_urdf(rng);
    const auto m = parse_urdf(xml, "urlike", ".");
    std::string why;
    ASSERT_TRUE(AnalyticIk::make(m, m.find_link("l8"), Pose::Identity(), &why)) << why << "\n" << xml;
    const Stats st = check_random_poses(m, m.find_link("l8"), 200, 100 + a);
    EXPECT_GE(st.found_original, st.poses - 1) << xml;
  }
}

// The Panda with q7 as the free parameter: seeded with the original q7, the configuration the
// pose came from is among the solutions.
TEST(AnalyticIk, PandaWithTheLastJointFree) {
  const auto m = shipped("panda");
  for (const char* tip : {"panda_link8", "panda_tcp"}) {
    const int t = m.find_link(tip);
    ASSERT_GE(t, 0) << tip;
    const auto ik = AnalyticIk::make(m, t);
    ASSERT_TRUE(ik) << tip;
    EXPECT_EQ(ik->free_joint(), m.joints[m.find_joint("panda_joint7")].q_index);
    RobotData d(m);
    Rng rng(21);
    std::vector<double> out(AnalyticIk::kMaxSolutions * m.dof());
    int found = 0, solutions = 0;
    std::vector<double> times;
    const int poses = 2000;
    for (int i = 0; i < poses; ++i) {
      const auto qt = random_configuration(m, rng);
      forward_kinematics(m, d, qt);
      const Pose target = d.link_poses[t];
      auto seed = random_configuration(m, rng);
      seed[ik->free_joint()] = qt[ik->free_joint()];
      const auto t0 = std::chrono::steady_clock::now();
      const int n = ik->solve(target, seed, out);
      times.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      solutions += n;
      bool original = false;
      for (int k = 0; k < n; ++k) {
        std::span<const double> q(out.data() + k * m.dof(), m.dof());
        EXPECT_LT(pose_error(m, d, t, q, target), 1e-6);
        EXPECT_EQ(q[ik->free_joint()], qt[ik->free_joint()]);
        bool same = true;
        for (int j : ik->joints()) same = same && std::abs(q[j] - qt[j]) < 1e-6;
        original = original || same;
      }
      found += original;
    }
    std::sort(times.begin(), times.end());
    std::printf("Panda (%s): %d/%d poses with their configuration found, %.2f solutions per pose, "
                "median %.2f us\n",
                tip, found, poses, double(solutions) / poses, times[times.size() / 2]);
    EXPECT_GE(found, poses - 2);
  }
}

// The 5-joint youBot: poses of its own configurations are reached exactly; a pose turned out
// of the arm's plane has no solution.
TEST(AnalyticIk, YoubotFiveJoints) {
  const auto m = shipped("youbot");
  const int tip = m.find_link("gripper_tcp");
  const Stats st = check_random_poses(m, tip, 2000, 8);
  std::printf("youBot: %d poses, %d with their configuration found, %.2f solutions per pose, "
              "median %.2f us\n",
              st.poses, st.found_original, double(st.solutions) / st.poses, st.median_us);
  EXPECT_GE(st.found_original, st.poses - 2);
  const auto ik = AnalyticIk::make(m, tip);
  ASSERT_TRUE(ik);
  RobotData d(m);
  Rng rng(9);
  std::vector<double> out(AnalyticIk::kMaxSolutions * m.dof());
  const auto q = random_configuration(m, rng);
  forward_kinematics(m, d, q);
  Pose tilted = d.link_poses[tip];
  tilted.linear() = tilted.linear() * Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix();
  tilted.linear() = Eigen::AngleAxisd(0.4, Vec3::UnitX()).toRotationMatrix() * tilted.linear();
  EXPECT_EQ(ik->solve(tilted, q, out), 0);
}

TEST(AnalyticIk, OtherArmsSayWhyNot) {
  std::string why;
  const auto youbot = shipped("youbot");
  EXPECT_FALSE(AnalyticIk::make(youbot, youbot.find_link("arm_link_3"), Pose::Identity(), &why));
  EXPECT_NE(why.find("not 5, 6 or 7"), std::string::npos) << why;
  // The UR5's shoulder link: one moving joint.
  const auto ur5 = shipped("ur5");
  EXPECT_FALSE(AnalyticIk::make(ur5, ur5.find_link("shoulder_link"), Pose::Identity(), &why));
}

TEST(AnalyticIk, UnreachablePosesGiveNoSolution) {
  const auto m = shipped("ur5");
  const auto ik = AnalyticIk::make(m, m.find_link("tool0"));
  ASSERT_TRUE(ik);
  std::vector<double> out(AnalyticIk::kMaxSolutions * m.dof());
  const std::vector<double> seed(m.dof(), 0.0);
  Pose far = Pose::Identity();
  far.translation() = Vec3(2.0, 0.3, 0.4);
  EXPECT_EQ(ik->solve(far, seed, out), 0);
  // Wrong sizes: nothing written.
  std::vector<double> small(3);
  EXPECT_EQ(ik->solve(Pose::Identity(), seed, small), 0);
}

}  // namespace
}  // namespace pickplan::robot
