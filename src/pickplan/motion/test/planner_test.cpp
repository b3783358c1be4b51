// RRT-Connect and the planner interface on the planar arm: solves around obstacles, paths
// re-checked exactly at a fine resolution, determinism, termination within the budget,
// every status with a message.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "motion_test_support.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/motion/planner.hpp"

namespace pickplan::motion {
namespace {

using testing::FunctionChecker;
using testing::planar_arm;
using testing::posts;

struct ArmWorld {
  robot::RobotModel model = planar_arm();
  collision::FclChecker fcl{model, posts()};
  PlanningContext ctx{&model, &fcl, nullptr};
};

// Start and goal on either side of the upper post: the straight motion hits it.
MotionRequest around_the_post() {
  MotionRequest r;
  r.start = {0.0, 0.0, 0.0};
  r.goals = {{1.4, 0.0, 0.0}};
  return r;
}

TEST(RrtConnect, SolvesAroundAPostAndThePathIsFreeAtAFineResolution) {
  ArmWorld w;
  const auto req = around_the_post();
  ASSERT_TRUE(w.fcl.motion_in_collision(req.start, req.goals[0], 0.01));
  auto planner = make_planner("rrtc");
  PlannerSettings s;
  s.seed = 3;
  s.resolution = 1.0 / 200;  // the posts are thin: 1/200 rad moves the arm's tip 5.5 mm
  const auto r = planner->plan(w.ctx, req, s);
  ASSERT_EQ(r.status, PlanStatus::kSolved) << r.message;
  ASSERT_GE(r.path.size(), 3u);
  EXPECT_EQ(r.path.front(), req.start);
  EXPECT_EQ(r.path.back(), req.goals[0]);
  EXPECT_EQ(r.goal_index, 0);
  EXPECT_EQ(r.seed, 3u);
  EXPECT_TRUE(path_is_free(w.fcl, r.path, s.resolution / 8));
  EXPECT_GT(r.stats.nodes, 2u);
  EXPECT_GT(r.stats.states_checked, 0u);
}

TEST(RrtConnect, SameSeedSamePathOtherSeedOtherPath) {
  ArmWorld w;
  auto planner = make_planner("rrtc");
  PlannerSettings s;
  s.seed = 11;
  const auto a = planner->plan(w.ctx, around_the_post(), s);
  const auto b = planner->plan(w.ctx, around_the_post(), s);
  ASSERT_EQ(a.status, PlanStatus::kSolved);
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.stats.nodes, b.stats.nodes);
  s.seed = 12;
  const auto c = make_planner("rrtc")->plan(w.ctx, around_the_post(), s);
  ASSERT_EQ(c.status, PlanStatus::kSolved);
  EXPECT_NE(a.path, c.path);
}

TEST(RrtConnect, StraightLineWhenFree) {
  ArmWorld w;
  MotionRequest r;
  r.start = {-1.2, 0.2, 0.1};
  r.goals = {{-1.0, 0.4, -0.2}};
  const auto res = make_planner("rrtc")->plan(w.ctx, r, {});
  ASSERT_EQ(res.status, PlanStatus::kSolved);
  EXPECT_EQ(res.path.size(), 2u);
}

TEST(RrtConnect, ReachesOneOfSeveralGoalsSkippingCollidingOnes) {
  ArmWorld w;
  MotionRequest r = around_the_post();
  const std::vector<double> in_post = {std::atan2(0.35, 0.6), 0.0, 0.0};
  ASSERT_TRUE(w.fcl.in_collision(in_post));
  r.goals = {in_post, {1.4, 0.0, 0.0}};
  const auto res = make_planner("rrtc")->plan(w.ctx, r, {});
  ASSERT_EQ(res.status, PlanStatus::kSolved) << res.message;
  EXPECT_EQ(res.goal_index, 1);
  EXPECT_EQ(res.path.back(), r.goals[1]);
}

TEST(RrtConnect, ContinuousJointTakesTheShortWayAndPathIsUnwrapped) {
  robot::RobotModel model = planar_arm(true);
  collision::FclChecker fcl(model, collision::Scene{});
  PlanningContext ctx{&model, &fcl, nullptr};
  MotionRequest r;
  r.start = {0.5, 0.5, 3.0};
  r.goals = {{0.5, 0.5, -3.0}};  // 0.28 rad apart the short way
  const auto res = make_planner("rrtc")->plan(ctx, r, {});
  ASSERT_EQ(res.status, PlanStatus::kSolved);
  ASSERT_EQ(res.path.size(), 2u);
  EXPECT_NEAR(res.path.back()[2], -3.0 + 2 * M_PI, 1e-12);
  EXPECT_NEAR(path_length(model, res.path), 2 * M_PI - 6.0, 1e-9);
}

TEST(RrtConnect, InactiveJointsStayAtTheStart) {
  ArmWorld w;
  MotionRequest r = around_the_post();
  r.active_joints = {0, 1};
  r.start = {0.0, 0.0, 0.7};
  r.goals = {{1.4, 0.0, 0.7}};
  const auto res = make_planner("rrtc")->plan(w.ctx, r, {});
  ASSERT_EQ(res.status, PlanStatus::kSolved) << res.message;
  for (const auto& q : res.path) EXPECT_EQ(q[2], 0.7);
  r.goals = {{1.4, 0.0, 0.2}};
  const auto bad = make_planner("rrtc")->plan(w.ctx, r, {});
  EXPECT_EQ(bad.status, PlanStatus::kInvalidRequest);
  EXPECT_NE(bad.message.find("j3"), std::string::npos) << bad.message;
}

// A checker under which only the start and the goal are free: nothing connects them, so the
// planner must stop at its budget.
TEST(RrtConnect, ReturnsWithinTheBudgetWhenEverythingElseIsBlocked) {
  const robot::RobotModel model = planar_arm();
  const std::vector<double> start = {0.0, 0.0, 0.0}, goal = {1.0, 1.0, 1.0};
  FunctionChecker blocked(3, [&](std::span<const double> q) {
    const bool is_start = std::equal(q.begin(), q.end(), start.begin());
    const bool is_goal = std::equal(q.begin(), q.end(), goal.begin());
    return !is_start && !is_goal;
  });
  PlanningContext ctx{&model, &blocked, nullptr};
  MotionRequest r;
  r.start = start;
  r.goals = {goal};
  for (double budget : {0.01, 0.05, 0.2}) {
    PlannerSettings s;
    s.budget_s = budget;
    const Stopwatch watch;
    const auto res = make_planner("rrtc")->plan(ctx, r, s);
    const double t = watch.seconds();
    EXPECT_EQ(res.status, PlanStatus::kTimeout);
    EXPECT_FALSE(res.message.empty());
    EXPECT_LE(t, budget + 0.010) << "budget " << budget;
    EXPECT_GE(t, budget * 0.9);
  }
}

TEST(Planner, EveryBadRequestGetsAStatusAndAMessage) {
  ArmWorld w;
  auto planner = make_planner("rrtc");
  const auto expect = [&](MotionRequest r, PlannerSettings s, PlanStatus st, const char* word) {
    const auto res = planner->plan(w.ctx, r, s);
    EXPECT_EQ(res.status, st) << word << ": " << res.message;
    EXPECT_NE(res.message.find(word), std::string::npos) << res.message;
    EXPECT_TRUE(res.path.empty());
  };
  const MotionRequest ok = around_the_post();
  MotionRequest r = ok;
  r.start = {0.0, 0.0};
  expect(r, {}, PlanStatus::kInvalidRequest, "joint values");
  r = ok;
  r.start[1] = NAN;
  expect(r, {}, PlanStatus::kInvalidRequest, "NaN");
  r = ok;
  r.start[1] = 2.9;
  expect(r, {}, PlanStatus::kInvalidRequest, "limits");
  r = ok;
  r.goals[0][0] = 3.5;
  expect(r, {}, PlanStatus::kInvalidGoal, "limits");
  r = ok;
  r.goals.clear();
  expect(r, {}, PlanStatus::kInvalidRequest, "no goal");
  r = ok;
  r.active_joints = {0, 7};
  expect(r, {}, PlanStatus::kInvalidRequest, "active joint");
  PlannerSettings s;
  s.budget_s = 0;
  expect(ok, s, PlanStatus::kInvalidRequest, "budget");
  s = {};
  s.resolution = -1;
  expect(ok, s, PlanStatus::kInvalidRequest, "resolution");
  r = ok;
  r.start = {std::atan2(0.35, 0.6), 0.0, 0.0};
  expect(r, {}, PlanStatus::kInvalidStart, "collision");
  r = ok;
  r.goals = {{std::atan2(-0.35, 0.6), 0.0, 0.0}};
  expect(r, {}, PlanStatus::kInvalidGoal, "collision");
}

TEST(Planner, UnknownPlannerNamesTheValidOnes) {
  try {
    make_planner("rrt-star-fast");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rrtc"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("ompl:RRTConnect"), std::string::npos);
  }
  EXPECT_THROW(make_planner("ompl:NoSuchPlanner"), InputError);
}

TEST(OmplAdapter, RrtConnectSolvesAroundThePostOnTheSameChecker) {
  ArmWorld w;
  auto planner = make_planner("ompl:RRTConnect");
  PlannerSettings s;
  s.budget_s = 2;
  s.resolution = 1.0 / 200;
  const auto r = planner->plan(w.ctx, around_the_post(), s);
  ASSERT_EQ(r.status, PlanStatus::kSolved) << r.message;
  EXPECT_EQ(r.path.front(), around_the_post().start);
  EXPECT_EQ(r.path.back(), around_the_post().goals[0]);
  EXPECT_TRUE(path_is_free(w.fcl, r.path, s.resolution / 8));
}

// The exact checker decides states the conservative one calls colliding near the ends: a
// goal inside the sphere model's margin (but exactly free) is still reached.
TEST(RrtConnect, ExactRecheckNearTheGoal) {
  const robot::RobotModel model = planar_arm();
  collision::Scene scene = posts();
  collision::FclChecker fcl(model, scene);
  // A conservative stand-in: colliding whenever FCL finds the arm within 2 cm of a post.
  collision::FclChecker probe(model, scene);
  FunctionChecker margin(3, [&](std::span<const double> q) {
    return probe.distance(q).distance < 0.02;
  });
  std::vector<double> goal = {1.4, 0.0, 0.0};
  // Walk the goal toward the post until it is within the margin but exactly free.
  while (probe.distance(goal).distance > 0.01) goal[0] -= 0.002;
  ASSERT_FALSE(fcl.in_collision(goal));
  ASSERT_TRUE(margin.in_collision(goal));
  MotionRequest r;
  r.start = {0.0, 0.0, 0.0};
  r.goals = {goal};
  PlanningContext only_margin{&model, &margin, nullptr};
  EXPECT_EQ(make_planner("rrtc")->plan(only_margin, r, {}).status, PlanStatus::kInvalidGoal);
  PlanningContext with_exact{&model, &margin, &fcl};
  const auto res = make_planner("rrtc")->plan(with_exact, r, {});
  ASSERT_EQ(res.status, PlanStatus::kSolved) << res.message;
  EXPECT_GT(res.stats.exact_rechecks, 0u);
  EXPECT_TRUE(path_is_free(fcl, res.path, 1.0 / 256));
}

}  // namespace
}  // namespace pickplan::motion
