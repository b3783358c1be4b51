// Simplification and time parameterization: paths stay free and end where they did,
// trajectories keep every velocity and acceleration limit at every sample, start and end at
// rest, stay within the blend deviation of the path, and stop at corners whose blend would
// collide.
#include <gtest/gtest.h>

#include <cmath>

#include "motion_test_support.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"

namespace pickplan::motion {
namespace {

using testing::FunctionChecker;
using testing::planar_arm;
using testing::posts;

// The posts are 12 cm across and the arm 1.1 m long: steps of 1/200 rad move its tip 5.5 mm.
constexpr double kResolution = 1.0 / 200;

struct ArmWorld {
  robot::RobotModel model = planar_arm();
  collision::FclChecker fcl{model, posts()};
  PlanningContext ctx{&model, &fcl, nullptr};
};

std::vector<std::vector<double>> planned(ArmWorld& w, std::uint64_t seed) {
  MotionRequest r;
  r.start = {0.0, 0.0, 0.0};
  r.goals = {{1.4, 0.0, 0.0}};
  PlannerSettings s;
  s.seed = seed;
  s.range = 0.3;  // many vertices to simplify
  s.resolution = kResolution;
  const auto res = make_planner("rrtc")->plan(w.ctx, r, s);
  EXPECT_EQ(res.status, PlanStatus::kSolved);
  return res.path;
}

// Distance from point p to the polyline `path` (joint space).
double to_polyline(const std::vector<double>& p, const std::vector<std::vector<double>>& path) {
  double best = 1e300;
  for (std::size_t i = 1; i < path.size(); ++i) {
    double ab = 0, ap = 0;
    for (std::size_t j = 0; j < p.size(); ++j) {
      ab += (path[i][j] - path[i - 1][j]) * (path[i][j] - path[i - 1][j]);
      ap += (p[j] - path[i - 1][j]) * (path[i][j] - path[i - 1][j]);
    }
    const double t = ab > 0 ? std::clamp(ap / ab, 0.0, 1.0) : 0.0;
    double d = 0;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double c = path[i - 1][j] + t * (path[i][j] - path[i - 1][j]) - p[j];
      d += c * c;
    }
    best = std::min(best, std::sqrt(d));
  }
  return best;
}

TEST(Simplify, ShorterFreeSameEnds) {
  ArmWorld w;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const auto path = planned(w, seed);
    SimplifySettings ss;
    ss.resolution = kResolution;
    ss.seed = seed;
    const auto r = simplify_path(w.ctx, {}, path, ss);
    EXPECT_EQ(r.path.front(), path.front());
    EXPECT_EQ(r.path.back(), path.back());
    EXPECT_LE(r.length_after, r.length_before + 1e-12);
    EXPECT_NEAR(r.length_before, path_length(w.model, path), 1e-12);
    EXPECT_NEAR(r.length_after, path_length(w.model, r.path), 1e-12);
    EXPECT_LE(r.path.size(), path.size());
    EXPECT_TRUE(path_is_free(w.fcl, r.path, 1.0 / 256)) << "seed " << seed;
  }
}

TEST(Simplify, SmoothingRoundsKeepThePathFree) {
  ArmWorld w;
  SimplifySettings s;
  s.smooth_rounds = 3;
  s.resolution = kResolution;
  const auto path = planned(w, 5);
  const auto r = simplify_path(w.ctx, {}, path, s);
  EXPECT_LE(r.length_after, r.length_before + 1e-12);
  EXPECT_TRUE(path_is_free(w.fcl, r.path, 1.0 / 256));
}

TEST(Simplify, RejectsAPathThatStartsInCollision) {
  ArmWorld w;
  const std::vector<std::vector<double>> bad = {{std::atan2(0.35, 0.6), 0, 0}, {0, 0, 0}};
  EXPECT_THROW(simplify_path(w.ctx, {}, bad, {}), InputError);
}

void expect_within_limits(const robot::JointTrajectory& t, const std::vector<double>& vmax,
                          const std::vector<double>& amax) {
  ASSERT_GE(t.points.size(), 2u);
  for (std::size_t j = 0; j < vmax.size(); ++j) {
    EXPECT_NEAR(t.points.front().velocities[j], 0, 1e-12);
    EXPECT_NEAR(t.points.back().velocities[j], 0, 1e-12);
  }
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const auto& p = t.points[k];
    if (k > 0) {
      EXPECT_GT(p.time_from_start, t.points[k - 1].time_from_start);
    }
    for (std::size_t j = 0; j < vmax.size(); ++j) {
      EXPECT_LE(std::abs(p.velocities[j]), vmax[j] * (1 + 1e-9)) << "point " << k << " joint " << j;
      EXPECT_LE(std::abs(p.accelerations[j]), amax[j] * (1 + 1e-9))
          << "point " << k << " of " << t.points.size() << " joint " << j << " v "
          << p.velocities[j] << (k > 0 ? " prev acc " : "")
          << (k > 0 ? t.points[k - 1].accelerations[j] : 0.0);
    }
  }
}

TEST(TimeParameterize, LimitsHoldAtEverySampleOnRandomPaths) {
  const robot::RobotModel model = planar_arm();
  PlanningContext ctx{&model, nullptr, nullptr};
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::vector<double>> path;
    const int n = 2 + static_cast<int>(rng.uniform_int(6));
    for (int i = 0; i < n; ++i)
      path.push_back({rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2)});
    TimeParameterizeSettings s;
    s.max_velocity = {rng.uniform(0.5, 2), rng.uniform(0.5, 2), rng.uniform(0.5, 3)};
    s.max_acceleration = {rng.uniform(1, 5), rng.uniform(1, 5), rng.uniform(1, 8)};
    s.max_deviation = rng.uniform(0.0, 0.2);
    s.output_step = trial % 2 ? 0.0 : 0.05;  // every grid point, or a thinned list
    const auto r = time_parameterize(ctx, {}, path, s);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_within_limits(r.trajectory, s.max_velocity, s.max_acceleration);
    EXPECT_EQ(r.trajectory.points.front().positions, path.front());
    for (std::size_t j = 0; j < 3; ++j)
      EXPECT_NEAR(r.trajectory.points.back().positions[j], path.back()[j], 1e-9);
    for (const auto& p : r.trajectory.points)
      EXPECT_LE(to_polyline(p.positions, path), s.max_deviation + 1e-9);
  }
}

TEST(TimeParameterize, AStraightPathIsBangBangWithinTheLimits) {
  // One joint, 1 rad, v 1 rad/s, a 2 rad/s²: accelerate 0.5 s over 0.25 rad, cruise 0.5 s,
  // brake 0.5 s: 1.5 s; the grid gives that within a few milliseconds.
  const robot::RobotModel model = planar_arm();
  PlanningContext ctx{&model, nullptr, nullptr};
  TimeParameterizeSettings s;
  s.max_velocity = {1, 1, 1};
  s.max_acceleration = {2, 2, 2};
  s.step = 0.001;
  const auto r = time_parameterize(ctx, {}, {{0, 0, 0}, {1, 0, 0}}, s);
  EXPECT_NEAR(r.trajectory.duration(), 1.5, 0.01);
  expect_within_limits(r.trajectory, s.max_velocity, s.max_acceleration);
}

TEST(TimeParameterize, ACollidingBlendBecomesAStop) {
  const robot::RobotModel model = planar_arm();
  // Everything free except a small region cutting the corner at (1, 1, 0).
  FunctionChecker corner(3, [](std::span<const double> q) {
    return std::hypot(q[0] - 0.97, q[1] - 0.97) < 0.02;
  });
  PlanningContext ctx{&model, &corner, nullptr};
  const std::vector<std::vector<double>> path = {{0, 1, 0}, {1, 1, 0}, {1, 0, 0}};
  TimeParameterizeSettings s;
  s.max_deviation = 0.1;
  const auto blocked = time_parameterize(ctx, {}, path, s);
  PlanningContext free_ctx{&model, nullptr, nullptr};
  const auto blended = time_parameterize(free_ctx, {}, path, s);
  EXPECT_EQ(blended.blends, 1);
  EXPECT_EQ(blended.stops, 0);
  EXPECT_EQ(blocked.blends + blocked.stops, 1);
  for (const auto& p : blocked.trajectory.points)
    EXPECT_FALSE(corner.in_collision(p.positions));
  EXPECT_GE(blocked.trajectory.duration(), blended.trajectory.duration());
}

TEST(TimeParameterize, InactiveJointsStillAndBadSettingsRejected) {
  const robot::RobotModel model = planar_arm();
  PlanningContext ctx{&model, nullptr, nullptr};
  const std::vector<int> active = {0, 1};
  const auto r = time_parameterize(ctx, active, {{0, 0, 0.5}, {1, 1, 0.5}}, {});
  for (const auto& p : r.trajectory.points) {
    EXPECT_EQ(p.positions[2], 0.5);
    EXPECT_EQ(p.velocities[2], 0.0);
  }
  EXPECT_EQ(r.trajectory.joint_names, (std::vector<std::string>{"j1", "j2", "j3"}));
  TimeParameterizeSettings s;
  s.velocity_scaling = 0;
  EXPECT_THROW(time_parameterize(ctx, {}, {{0, 0, 0}, {1, 0, 0}}, s), InputError);
  s = {};
  s.max_acceleration = {1, 1};
  EXPECT_THROW(time_parameterize(ctx, {}, {{0, 0, 0}, {1, 0, 0}}, s), InputError);
  EXPECT_THROW(time_parameterize(ctx, {}, {{0, 0}}, {}), InputError);
}

TEST(Trajectory, JsonRoundTripAndBadInput) {
  const robot::RobotModel model = planar_arm();
  PlanningContext ctx{&model, nullptr, nullptr};
  const auto r = time_parameterize(ctx, {}, {{0, 0, 0}, {1, 0.5, 0}}, {});
  const auto text = robot::to_json(r.trajectory);
  const auto back = robot::parse_trajectory_json(text, "t.json");
  ASSERT_EQ(back.points.size(), r.trajectory.points.size());
  EXPECT_EQ(back.joint_names, r.trajectory.joint_names);
  EXPECT_DOUBLE_EQ(back.duration(), r.trajectory.duration());
  EXPECT_THROW(robot::parse_trajectory_json("{", "t.json"), InputError);
  EXPECT_THROW(robot::parse_trajectory_json(
                   R"({"joint_names":["a"],"points":[{"positions":[1,2],"velocities":[0],)"
                   R"("accelerations":[0],"time_from_start":0}]})",
                   "t.json"),
               InputError);
}

}  // namespace
}  // namespace pickplan::motion
