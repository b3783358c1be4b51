// Pose goals (a grasp set): IK-RRT and the planners that take joint goals, on the shipped UR5
// (closed-form IK) and the shipped Panda (numeric IK), with an obstacle in the workspace.
// Every path ends at a configuration whose tool frame is the pose the result names, and is
// free at a fine resolution by the exact checker.
#include <gtest/gtest.h>

#include <filesystem>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/motion/planner.hpp"
#include "motion_test_support.hpp"
#include "pickplan/motion/planning_robot.hpp"

namespace pickplan::motion {
namespace {

namespace fs = std::filesystem;

struct World {
  PlanningRobot robot;
  std::unique_ptr<collision::FclChecker> fcl;
  PlanningContext ctx;
  int tip = -1;
  std::vector<double> start;

  World(const std::string& name, const std::string& tip_link) {
    const fs::path dir = fs::path(PICKPLAN_SOURCE_DIR) / "data/robots" / name;
    robot = load_planning_robot(dir / (name + ".urdf"), dir / (name + ".srdf"));
    collision::Scene scene;
    collision::SceneObject pillar;
    pillar.name = "pillar";
    robot::Pose p = robot::Pose::Identity();
    p.translation() = robot::Vec3(0.45, 0.0, 0.3);
    pillar.shapes.push_back(collision::Shape::box(robot::Vec3(0.12, 0.12, 0.6), p));
    scene.objects.push_back(pillar);
    fcl = std::make_unique<collision::FclChecker>(robot.model, robot.links, scene);
    ctx = {&robot.model, fcl.get(), nullptr};
    tip = robot.model.find_link(tip_link);
    start.assign(robot.model.dof(), 0.0);
    for (int i = 0; i < robot.model.dof(); ++i) {
      const auto& J = robot.model.joints[robot.model.q_joints[i]];
      if (J.has_position_limits) start[i] = 0.5 * (J.lower + J.upper);
    }
  }

  /// Tool poses of `n` random collision-free configurations.
  std::vector<robot::Pose> free_poses(int n, std::uint64_t seed) {
    Rng rng(seed);
    robot::RobotData d(robot.model);
    std::vector<robot::Pose> out;
    while (static_cast<int>(out.size()) < n) {
      const auto q = robot::random_configuration(robot.model, rng);
      if (fcl->in_collision(q)) continue;
      robot::forward_kinematics(robot.model, d, q);
      out.push_back(d.link_poses[tip]);
    }
    return out;
  }

  MotionRequest request(std::vector<robot::Pose> poses) const {
    MotionRequest r;
    r.start = start;
    r.pose_goals.link = tip;
    r.pose_goals.poses = std::move(poses);
    return r;
  }

  void expect_reaches(const MotionRequest& req, const MotionResult& r) {
    ASSERT_EQ(r.status, PlanStatus::kSolved) << r.message;
    ASSERT_GE(r.goal_index, 0);
    ASSERT_LT(r.goal_index, static_cast<int>(req.pose_goals.poses.size()));
    robot::RobotData d(robot.model);
    robot::forward_kinematics(robot.model, d, r.path.back());
    const robot::Pose& got = d.link_poses[tip];
    const robot::Pose& want = req.pose_goals.poses[r.goal_index];
    EXPECT_LT((got.translation() - want.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(got.linear().transpose() * want.linear()).angle(), 1e-3);
    EXPECT_EQ(r.path.front(), req.start);
    EXPECT_TRUE(path_is_free(*fcl, r.path, 1.0 / 256));
    EXPECT_GT(r.stats.ik_calls, 0u);
    EXPECT_GT(r.stats.ik_goals, 0u);
  }
};

World& ur5() {
  static World w("ur5", "tool0");
  return w;
}

TEST(IkRrt, Ur5ReachesOneOfAGraspSetWithClosedFormIk) {
  World& w = ur5();
  const auto req = w.request(w.free_poses(20, 1));
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    const auto r = make_planner("ikrrt")->plan(w.ctx, req, s);
    w.expect_reaches(req, r);
    EXPECT_TRUE(r.stats.analytic_ik);
    EXPECT_EQ(r.seed, seed);
  }
}

TEST(IkRrt, SameSeedSamePath) {
  World& w = ur5();
  const auto req = w.request(w.free_poses(10, 2));
  PlannerSettings s;
  s.seed = 4;
  auto planner = make_planner("ikrrt");
  const auto a = planner->plan(w.ctx, req, s);
  const auto b = make_planner("ikrrt")->plan(w.ctx, req, s);
  ASSERT_EQ(a.status, PlanStatus::kSolved) << a.message;
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.goal_index, b.goal_index);
  EXPECT_EQ(a.stats.ik_calls, b.stats.ik_calls);
}

TEST(PoseGoals, JointGoalPlannersSolveTheIkFirst) {
  World& w = ur5();
  const auto req = w.request(w.free_poses(5, 3));
  for (const char* name : {"rrtc", "ompl:RRTConnect"}) {
    const auto r = make_planner(name)->plan(w.ctx, req, {});
    w.expect_reaches(req, r);
    EXPECT_EQ(r.stats.ik_calls, 5u) << name;
    EXPECT_TRUE(r.stats.analytic_ik);
  }
}

TEST(PoseGoals, UnreachablePosesAreNoIkWithinTheBudget) {
  World& w = ur5();
  robot::Pose far = robot::Pose::Identity();
  far.translation() = robot::Vec3(3.0, 0.0, 0.5);
  const auto req = w.request({far, far});
  for (const char* name : {"rrtc", "ikrrt"}) {
    PlannerSettings s;
    s.budget_s = 0.5;
    const auto r = make_planner(name)->plan(w.ctx, req, s);
    EXPECT_EQ(r.status, PlanStatus::kNoIk) << name << ": " << r.message;
    EXPECT_NE(r.message.find("tool0"), std::string::npos) << r.message;
    EXPECT_LT(r.stats.total_s, 0.1) << name;  // closed form: every pose tried once, then done
  }
}

TEST(PoseGoals, PosesInsideAnObstacleAreInvalidGoals) {
  World& w = ur5();
  // The tool frame inside the pillar, pointing down: every IK branch collides.
  robot::Pose in = robot::Pose::Identity();
  in.translation() = robot::Vec3(0.45, 0.0, 0.3);
  in.linear() = Eigen::AngleAxisd(M_PI, robot::Vec3::UnitX()).toRotationMatrix();
  const auto req = w.request({in});
  for (const char* name : {"rrtc", "ikrrt"}) {
    const auto r = make_planner(name)->plan(w.ctx, req, {});
    EXPECT_EQ(r.status, PlanStatus::kInvalidGoal) << name << ": " << r.message;
    EXPECT_NE(r.message.find("collision"), std::string::npos) << r.message;
  }
}

TEST(PoseGoals, BadRequestsSayWhy) {
  World& w = ur5();
  auto req = w.request(w.free_poses(1, 4));
  auto planner = make_planner("ikrrt");
  {
    auto both = req;
    both.goals.push_back(req.start);
    const auto r = planner->plan(w.ctx, both, {});
    EXPECT_EQ(r.status, PlanStatus::kInvalidRequest);
    EXPECT_NE(r.message.find("both"), std::string::npos) << r.message;
  }
  {
    auto bad = req;
    bad.pose_goals.link = 999;
    EXPECT_EQ(planner->plan(w.ctx, bad, {}).status, PlanStatus::kInvalidRequest);
  }
  {
    auto bad = req;
    bad.pose_goals.poses[0].translation().x() = std::nan("");
    const auto r = planner->plan(w.ctx, bad, {});
    EXPECT_EQ(r.status, PlanStatus::kInvalidRequest);
    EXPECT_NE(r.message.find("pose goal 0"), std::string::npos) << r.message;
  }
  {
    auto bad = req;
    bad.pose_goals.poses[0].linear() *= 2;  // not a rotation
    EXPECT_EQ(planner->plan(w.ctx, bad, {}).status, PlanStatus::kInvalidRequest);
  }
}

TEST(IkRrt, PandaWithClosedFormIkAndItsLastJointFree) {
  World w("panda", "panda_link8");
  // The shipped Panda's ready pose as the start.
  w.start = {0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0.035, 0.035};
  w.start.resize(w.robot.model.dof(), 0.0);
  ASSERT_FALSE(w.fcl->in_collision(w.start));
  const auto req = w.request(w.free_poses(10, 5));
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    s.budget_s = 2;
    const auto r = make_planner("ikrrt")->plan(w.ctx, req, s);
    w.expect_reaches(req, r);
    EXPECT_TRUE(r.stats.analytic_ik);
  }
}

// The 5-joint youBot: closed form (poses it can reach: FK of its own configurations).
TEST(IkRrt, YoubotWithClosedFormIk) {
  World w("youbot", "gripper_tcp");
  ASSERT_FALSE(w.fcl->in_collision(w.start));
  const auto req = w.request(w.free_poses(10, 6));
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    s.budget_s = 2;
    for (const char* name : {"ikrrt", "rrtc"}) {
      const auto r = make_planner(name)->plan(w.ctx, req, s);
      w.expect_reaches(req, r);
      EXPECT_TRUE(r.stats.analytic_ik);
    }
  }
}

// The planar 3-joint arm has no closed form here: numeric IK, around two posts.
TEST(IkRrt, PlanarArmWithNumericIk) {
  const robot::RobotModel model = testing::planar_arm();
  collision::FclChecker fcl(model, testing::posts());
  PlanningContext ctx{&model, &fcl, nullptr};
  const int tip = model.find_link("l3");
  Rng rng(3);
  robot::RobotData d(model);
  MotionRequest req;
  req.start = {0.0, 0.0, 0.0};
  req.pose_goals.link = tip;
  while (req.pose_goals.poses.size() < 5) {
    const auto q = robot::random_configuration(model, rng);
    if (fcl.in_collision(q)) continue;
    robot::forward_kinematics(model, d, q);
    req.pose_goals.poses.push_back(d.link_poses[tip]);
  }
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    s.resolution = 1.0 / 200;
    for (const char* name : {"ikrrt", "rrtc"}) {
      const auto r = make_planner(name)->plan(ctx, req, s);
      ASSERT_EQ(r.status, PlanStatus::kSolved) << name << ": " << r.message;
      EXPECT_FALSE(r.stats.analytic_ik);
      robot::forward_kinematics(model, d, r.path.back());
      EXPECT_LT((d.link_poses[tip].translation() -
                 req.pose_goals.poses[r.goal_index].translation()).norm(), 1e-4);
      EXPECT_TRUE(path_is_free(fcl, r.path, 1.0 / 800));
    }
  }
}

}  // namespace
}  // namespace pickplan::motion
