// Orientation path constraints on the shipped Panda at its demo table (a crate in the middle):
// the hand kept pointing down within 10° from one side of the crate to the other. Every state
// of the raw and simplified paths and every point of the time-parameterized trajectory keeps
// the constraint; the paths are free for the exact checker at a fine resolution.
#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/motion/constraint.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/motion/simplify.hpp"
#include "pickplan/motion/time_parameterize.hpp"
#include "pickplan/robot/analytic_ik.hpp"

namespace pickplan::motion {
namespace {

namespace fs = std::filesystem;
constexpr double kTol = 10 * std::numbers::pi / 180;

struct Table {
  PlanningRobot robot;
  collision::Scene scene;
  std::unique_ptr<collision::SphereChecker> sphere;
  std::unique_ptr<collision::FclChecker> fcl;
  PlanningContext ctx;
  std::vector<int> active;
  int hand = -1;
  OrientationConstraint down;

  Table() {
    const fs::path src = PICKPLAN_SOURCE_DIR;
    robot = load_planning_robot(src / "data/robots/panda/panda.urdf", src / "data/robots/panda/panda.srdf");
    scene = collision::load_planning_scene(src / "data/scenes/panda_table.yaml");
    sphere = std::make_unique<collision::SphereChecker>(robot.model, robot.spheres, scene, robot.acm);
    fcl = std::make_unique<collision::FclChecker>(robot.model, robot.links, scene);
    ctx = {&robot.model, sphere.get(), fcl.get()};
    active = group_active_joints(robot, "arm");
    hand = robot.model.find_link("panda_hand");
    down.link = hand;
    down.target.linear() = Eigen::AngleAxisd(std::numbers::pi, robot::Vec3::UnitX()).toRotationMatrix();
    down.tolerance = robot::Vec3(kTol, kTol, 4.0);  // the roll about the hand's axis is free
  }

  /// A free configuration with the hand pointing down at (x, y, z), by closed-form IK.
  std::vector<double> down_at(double x, double y, double z) {
    const auto ik = robot::AnalyticIk::make(robot.model, robot.model.find_link("panda_link8"));
    EXPECT_TRUE(ik);
    robot::Pose T = robot::Pose::Identity();
    T.linear() = down.target.linear() *
                 Eigen::AngleAxisd(-std::numbers::pi / 4, robot::Vec3::UnitZ()).toRotationMatrix();
    T.translation() = robot::Vec3(x, y, z);
    std::vector<double> seed = {0, -0.3, 0, -2.2, 0, 2.0, 0.785, 0.04};
    std::vector<double> out(robot::AnalyticIk::kMaxSolutions * seed.size());
    for (double q7 = -2.8; q7 <= 2.8; q7 += 0.1) {
      seed[6] = q7;
      const int n = ik->solve(T, seed, out);
      for (int k = 0; k < n; ++k) {
        std::vector<double> q(out.begin() + k * seed.size(), out.begin() + (k + 1) * seed.size());
        if (!fcl->in_collision(q) && !sphere->in_collision(q)) return q;
      }
    }
    ADD_FAILURE() << "no free down-pointing configuration at " << x << " " << y << " " << z;
    return seed;
  }

  double worst_error(const std::vector<double>& q) {
    robot::RobotData d(robot.model);
    const robot::Vec3 e = orientation_error(robot.model, d, down, q);
    return std::max(std::abs(e.x()), std::abs(e.y()));
  }
};

TEST(PathConstraint, HandKeptPointingDownAroundTheCrate) {
  Table t;
  MotionRequest req;
  req.start = t.down_at(0.55, -0.3, 0.30);
  req.goals = {t.down_at(0.55, 0.3, 0.30)};
  req.active_joints = t.active;
  req.path_constraint = t.down;
  ASSERT_LT(t.worst_error(req.start), 1e-6);
  // The straight motion passes through the crate.
  ASSERT_TRUE(t.fcl->motion_in_collision(req.start, req.goals[0], 0.01));
  int solved = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    s.budget_s = 2;
    const auto r = make_planner("rrtc")->plan(t.ctx, req, s);
    if (r.status != PlanStatus::kSolved) {
      ADD_FAILURE() << "seed " << seed << ": " << r.message;
      continue;
    }
    ++solved;
    std::printf("seed %llu: %zu waypoints, %.1f ms, %zu nodes\n", static_cast<unsigned long long>(seed),
                r.path.size(), 1e3 * r.stats.total_s, r.stats.nodes);
    ConstrainedContext cc(t.ctx, t.down, req.active_joints, s.resolution);
    // Every state of the path at a fine resolution: constraint kept, no collision.
    for (std::size_t i = 1; i < r.path.size(); ++i) {
      const int n = 64;
      for (int k = 0; k <= n; ++k) {
        std::vector<double> q(r.path[i].size());
        for (std::size_t j = 0; j < q.size(); ++j)
          q[j] = r.path[i - 1][j] + (r.path[i][j] - r.path[i - 1][j]) * k / n;
        EXPECT_LE(t.worst_error(q), kTol) << "seed " << seed << " edge " << i;
      }
    }
    EXPECT_TRUE(path_is_free(*t.fcl, r.path, 1.0 / 256));
    const auto simple = simplify_path(cc.context(), req.active_joints, r.path, {});
    for (const auto& q : simple.path) EXPECT_LE(t.worst_error(q), kTol);
    const auto tp = time_parameterize(cc.context(), req.active_joints, simple.path);
    for (const auto& p : tp.trajectory.points) EXPECT_LE(t.worst_error(p.positions), kTol);
  }
  EXPECT_EQ(solved, 10);
}

TEST(PathConstraint, StartOrGoalOutsideTheConstraintSaySo) {
  Table t;
  MotionRequest req;
  req.start = t.down_at(0.55, -0.3, 0.30);
  req.goals = {t.down_at(0.55, 0.3, 0.30)};
  req.active_joints = t.active;
  req.path_constraint = t.down;
  auto tilted = req;
  tilted.path_constraint->target.linear() =
      tilted.path_constraint->target.linear() * Eigen::AngleAxisd(0.5, robot::Vec3::UnitX()).toRotationMatrix();
  const auto r = make_planner("rrtc")->plan(t.ctx, tilted, {});
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_NE(r.message.find("orientation constraint"), std::string::npos) << r.message;
  auto bad = req;
  bad.path_constraint->tolerance.x() = -1;
  EXPECT_EQ(make_planner("rrtc")->plan(t.ctx, bad, {}).status, PlanStatus::kInvalidRequest);
  bad = req;
  bad.path_constraint->link = 999;
  EXPECT_EQ(make_planner("rrtc")->plan(t.ctx, bad, {}).status, PlanStatus::kInvalidRequest);
}

}  // namespace
}  // namespace pickplan::motion
