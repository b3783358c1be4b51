#include "pickplan/robot/ik.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "pickplan/core/rng.hpp"
#include "test_support.hpp"

namespace pickplan::robot {
namespace {

struct Arm {
  const char* file;
  const char* tip;
};

// Random reachable poses (FK of random in-limit configurations), IK from a random seed.
void check_arm(const Arm& arm, int poses, double min_rate) {
  const auto m = load_urdf(pickplan::testing::shared_data() / arm.file);
  const int tip = m.find_link(arm.tip);
  ASSERT_GE(tip, 0);
  RobotData d(m);
  Rng rng(7);
  auto random_q = [&] { return random_configuration(m, rng); };

  int solved = 0;
  std::vector<double> times;
  for (int t = 0; t < poses; ++t) {
    const auto qt = random_q();
    forward_kinematics(m, d, qt);
    const Pose target = d.link_poses[tip];
    const auto seed = random_q();
    IkSettings s;
    s.seed = static_cast<std::uint64_t>(t);
    s.timeout_s = 0.5;
    const auto r = solve_ik(m, d, tip, target, seed, s);
    times.push_back(r.time_s);
    if (r.status != Status::kOk) continue;
    // Verify independently.
    forward_kinematics(m, d, r.solutions[0].q);
    const Pose got = d.link_poses[tip];
    const double pe = (got.translation() - target.translation()).norm();
    const double re = Eigen::AngleAxisd(got.linear() * target.linear().transpose()).angle();
    EXPECT_LE(pe, 1e-4);
    EXPECT_LE(std::abs(re), 1e-3);
    for (int i = 0; i < m.dof(); ++i) {
      const auto& j = m.joints[m.q_joints[i]];
      if (j.has_position_limits) {
        EXPECT_GE(r.solutions[0].q[i], j.lower);
        EXPECT_LE(r.solutions[0].q[i], j.upper);
      }
    }
    ++solved;
  }
  std::sort(times.begin(), times.end());
  const double rate = static_cast<double>(solved) / poses;
  std::printf("%s: %d/%d solved (%.2f%%), median %.3f ms\n", arm.file, solved, poses, 100 * rate,
              1e3 * times[times.size() / 2]);
  EXPECT_GE(rate, min_rate);
}

// Issue 5: ≥ 99.5 % of 10,000 random reachable poses. PICKPLAN_IK_TEST_POSES overrides the
// count (the sanitizer preset uses fewer).
int poses() {
  const char* e = std::getenv("PICKPLAN_IK_TEST_POSES");
  return e ? std::atoi(e) : 10000;
}

TEST(Ik, PandaRandomReachablePoses) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  check_arm({"robots/panda/panda.urdf", "panda_link8"}, poses(), 0.995);
}

TEST(Ik, Ur5RandomReachablePoses) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  check_arm({"robots/ur5/ur5.urdf", "tool0"}, poses(), 0.995);
}

TEST(Ik, SeveralDistinctSolutionsRankedBySeedDistance) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = load_urdf(pickplan::testing::shared_data() / "robots/panda/panda.urdf");
  RobotData d(m);
  const int tip = m.find_link("panda_link8");
  std::vector<double> q = {0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6};
  forward_kinematics(m, d, q);
  const Pose target = d.link_poses[tip];
  IkSettings s;
  s.max_solutions = 4;
  s.timeout_s = 1.0;
  const auto r = solve_ik(m, d, tip, target, q, s);
  ASSERT_EQ(r.status, Status::kOk);
  ASSERT_GE(r.solutions.size(), 2u);                 // a 7-DoF arm has a continuum of solutions
  EXPECT_LT(r.solutions[0].distance_to_seed, 1e-3);  // the seed itself solves it
  for (std::size_t i = 1; i < r.solutions.size(); ++i) {
    EXPECT_GE(r.solutions[i].distance_to_seed, r.solutions[i - 1].distance_to_seed);
  }
  // Same seed, same answer.
  const auto r2 = solve_ik(m, d, tip, target, q, s);
  ASSERT_EQ(r2.solutions.size(), r.solutions.size());
  EXPECT_EQ(r2.solutions.back().q, r.solutions.back().q);
}

TEST(Ik, UnreachableReportsResidualAndBadInputThrows) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = load_urdf(pickplan::testing::shared_data() / "robots/panda/panda.urdf");
  RobotData d(m);
  const int tip = m.find_link("panda_link8");
  Pose far = Pose::Identity();
  far.translation() = Vec3(3, 0, 0.5);  // 3 m away: beyond the 0.85 m reach
  IkSettings s;
  s.max_attempts = 5;
  std::vector<double> q(7, 0.0);
  const auto r = solve_ik(m, d, tip, far, q, s);
  EXPECT_EQ(r.status, Status::kNoResult);
  EXPECT_GT(r.best.position_error, 1.5);
  EXPECT_EQ(r.best.q.size(), 7u);
  EXPECT_THROW(solve_ik(m, d, tip, far, std::vector<double>(3, 0.0), s), InputError);
  EXPECT_THROW(solve_ik(m, d, 999, far, q, s), InputError);
}

}  // namespace
}  // namespace pickplan::robot
