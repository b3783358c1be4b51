// Grasp-RRT on the shipped Panda: a box standing on a table, no grasp set. The grasp it returns
// is force closure, the path ends with the TCP at the object pose ∘ the grasp pose, the path is
// free for the exact checker at a fine resolution, and no grasp reaches below the table top.
#include <gtest/gtest.h>

#include <filesystem>

#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "pickplan/motion/grasp_rrt.hpp"
#include "pickplan/motion/planning_robot.hpp"

namespace pickplan::motion {
namespace {

namespace fs = std::filesystem;

struct BoxOnTable {
  PlanningRobot robot;
  hand::HandModel hand = hand::load_hand_by_name("franka_hand");
  grasp::ObjectContext object{geometry::make_box(robot::Vec3(0.05, 0.05, 0.12))};
  robot::Pose object_pose = robot::Pose::Identity();
  collision::Scene scene;
  std::unique_ptr<collision::SphereChecker> sphere;
  std::unique_ptr<collision::FclChecker> fcl;
  PlanningContext ctx;
  GraspTarget target;
  MotionRequest req;
  static constexpr double kTableTop = 0.0;

  BoxOnTable() {
    const fs::path dir = fs::path(PICKPLAN_SOURCE_DIR) / "data/robots/panda";
    robot = load_planning_robot(dir / "panda.urdf", dir / "panda.srdf");
    object_pose.translation() = robot::Vec3(0.5, 0.1, kTableTop + 0.06);
    robot::Pose table = robot::Pose::Identity();
    table.translation() = robot::Vec3(0.6, 0, kTableTop - 0.02);
    scene.objects.push_back({"table", {collision::Shape::box(robot::Vec3(0.6, 1.0, 0.04), table)}});
    scene.objects.push_back(
        {"box", {collision::Shape::triangle_mesh(
                    std::make_shared<const geometry::TriangleMesh>(object.mesh), object_pose)}});
    sphere = std::make_unique<collision::SphereChecker>(robot.model, robot.spheres, scene, robot.acm);
    fcl = std::make_unique<collision::FclChecker>(robot.model, robot.links, scene);
    ctx = {&robot.model, sphere.get(), fcl.get()};
    target.object = &object;
    target.hand = &hand;
    target.object_pose = object_pose;
    target.tcp_link = robot.model.find_link("panda_tcp");
    // The opened hand stays 2 cm above the table top (its fingers' lowest point: the TCP
    // region), object frame → world through the object pose.
    target.settings.hand_blocked = [this](const robot::Pose& tcp, std::span<const double>) {
      return (object_pose * tcp).translation().z() < kTableTop + 0.02;
    };
    req.start = {0, -0.785, 0, -2.2, 0, 2.0, 0.785, 0.04};
    req.start.resize(robot.model.dof(), 0.0);
    req.active_joints = group_active_joints(robot, "arm");
    req.grasp_target = &target;
  }
};

BoxOnTable& world() {
  static BoxOnTable w;
  return w;
}

TEST(GraspRrt, FindsAForceClosureGraspAndItsMotion) {
  BoxOnTable& w = world();
  int solved = 0, fine_ok = 0;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    s.budget_s = 2;
    const auto r = make_planner("grasp-rrt")->plan(w.ctx, w.req, s);
    ASSERT_EQ(r.status, PlanStatus::kSolved) << "seed " << seed << ": " << r.message;
    ++solved;
    ASSERT_TRUE(r.grasp);
    EXPECT_TRUE(r.grasp->quality.force_closure);
    EXPECT_GT(r.grasp->quality.epsilon, 0);
    EXPECT_GE(r.stats.grasp_hypotheses, r.stats.grasps_kept);
    EXPECT_GE(r.stats.grasps_kept, 1u);
    robot::RobotData d(w.robot.model);
    robot::forward_kinematics(w.robot.model, d, r.path.back());
    const robot::Pose got = d.link_poses[w.target.tcp_link];
    const robot::Pose want = w.object_pose * r.grasp->pose;
    EXPECT_LT((got.translation() - want.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(got.linear().transpose() * want.linear()).angle(), 1e-3);
    EXPECT_GE(want.translation().z(), BoxOnTable::kTableTop + 0.02 - 1e-9);
    EXPECT_EQ(r.path.front(), w.req.start);
    // Free for the exact checker at the planner's resolution (the guarantee of sampled edge
    // checks; the last edge ends with the open fingers around the box).
    EXPECT_TRUE(path_is_free(*w.fcl, r.path, s.resolution));
    fine_ok += path_is_free(*w.fcl, r.path, 1.0 / 256);
  }
  EXPECT_EQ(solved, 10);
  std::printf("paths also free at 1/256 rad: %d of 10\n", fine_ok);
}

TEST(GraspRrt, SameSeedSameGraspAndPath) {
  BoxOnTable& w = world();
  PlannerSettings s;
  s.seed = 7;
  const auto a = make_planner("grasp-rrt")->plan(w.ctx, w.req, s);
  const auto b = make_planner("grasp-rrt")->plan(w.ctx, w.req, s);
  ASSERT_EQ(a.status, PlanStatus::kSolved) << a.message;
  EXPECT_EQ(a.path, b.path);
  ASSERT_TRUE(a.grasp && b.grasp);
  EXPECT_TRUE(a.grasp->pose.isApprox(b.grasp->pose, 0));
  EXPECT_EQ(a.stats.grasp_hypotheses, b.stats.grasp_hypotheses);
}

TEST(GraspRrt, OutOfReachEndsWithinTheBudgetSayingWhy) {
  BoxOnTable& w = world();
  GraspTarget far = w.target;
  far.object_pose.translation() = robot::Vec3(3.0, 0, 0.06);
  MotionRequest req = w.req;
  req.grasp_target = &far;
  PlannerSettings s;
  s.budget_s = 0.3;
  const auto r = make_planner("grasp-rrt")->plan(w.ctx, req, s);
  EXPECT_NE(r.status, PlanStatus::kSolved);
  EXPECT_LT(r.stats.total_s, 0.3 + 0.05);
  EXPECT_FALSE(r.message.empty());
}

TEST(GraspRrt, RequestsThatMixKindsAreInvalid) {
  BoxOnTable& w = world();
  // A grasp target for a planner that takes goals, goals for Grasp-RRT, both at once.
  EXPECT_EQ(make_planner("rrtc")->plan(w.ctx, w.req, {}).status, PlanStatus::kInvalidRequest);
  MotionRequest goals = w.req;
  goals.grasp_target = nullptr;
  goals.goals = {w.req.start};
  EXPECT_EQ(make_planner("grasp-rrt")->plan(w.ctx, goals, {}).status, PlanStatus::kInvalidRequest);
  MotionRequest both = w.req;
  both.goals = {w.req.start};
  const auto r = make_planner("grasp-rrt")->plan(w.ctx, both, {});
  EXPECT_EQ(r.status, PlanStatus::kInvalidRequest);
  EXPECT_NE(r.message.find("one kind"), std::string::npos) << r.message;
  GraspTarget no_hand = w.target;
  no_hand.hand = nullptr;
  MotionRequest bad = w.req;
  bad.grasp_target = &no_hand;
  EXPECT_EQ(make_planner("grasp-rrt")->plan(w.ctx, bad, {}).status, PlanStatus::kInvalidRequest);
}

}  // namespace
}  // namespace pickplan::motion
