#include "pickplan/collision/mbm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include "mbm_data.hpp"
#include "pickplan/core/error.hpp"
#include "test_support.hpp"

namespace pickplan::collision {
namespace {

using ::pickplan::testing::shared_data;

robot::RobotModel panda() { return robot::load_urdf(shared_data() / "robots/panda/panda.urdf"); }

TEST(Mbm, AllPandaProblemsLoad) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = panda();
  const auto& problems = testing::MbmData::problems("panda");
  ASSERT_EQ(problems.size(), 700u);
  std::map<std::string, int> per_scene;
  std::size_t shapes = 0;
  const auto& scenes = testing::MbmData::panda_scenes();
  ASSERT_EQ(scenes.size(), problems.size());
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const auto& p = problems[i];
    const Scene& s = scenes[i];
    EXPECT_FALSE(s.objects.empty()) << p.scene;
    shapes += s.num_shapes();
    for (const auto& o : s.objects)
      for (const auto& sh : o.shapes) {
        EXPECT_TRUE(sh.kind == Shape::Kind::kBox || sh.kind == Shape::Kind::kCylinder);
        EXPECT_TRUE(sh.pose.matrix().allFinite());
        EXPECT_NEAR(sh.pose.linear().determinant(), 1.0, 1e-9);
      }
    const auto r = load_motion_plan_request(p.request, m);
    ASSERT_EQ(r.start.size(), 7u);
    ASSERT_EQ(r.goal.size(), 7u);
    EXPECT_EQ(r.group_name, "panda_arm");
    ++per_scene[p.scene_name];
  }
  EXPECT_EQ(per_scene.size(), 7u);
  for (const auto& [name, n] : per_scene) EXPECT_EQ(n, 100) << name;
  EXPECT_GT(shapes, 700u);
}

// The known first problem of box_panda: values copied from the file by hand.
TEST(Mbm, BoxPandaProblem1Values) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = panda();
  const auto& problems = testing::MbmData::problems("panda");
  ASSERT_FALSE(problems.empty());
  const testing::MbmProblem* p = nullptr;
  for (const auto& q : problems)
    if (q.scene_name == "box_panda" && q.scene.filename() == "scene0001.yaml") p = &q;
  ASSERT_NE(p, nullptr);
  const Scene s = load_planning_scene(p->scene);
  const int can = s.find_object("Can1");
  ASSERT_GE(can, 0);
  const Shape& c = s.objects[can].shapes.at(0);
  EXPECT_EQ(c.kind, Shape::Kind::kCylinder);
  EXPECT_DOUBLE_EQ(c.length, 0.14);  // dimensions [height, radius]
  EXPECT_DOUBLE_EQ(c.radius, 0.03);
  EXPECT_NEAR(c.pose.translation().x(), 0.5408380884576693, 1e-15);
  EXPECT_NEAR(c.pose.translation().z(), -0.3762264457751537, 1e-15);
  const Eigen::Quaterniond q(c.pose.linear());
  EXPECT_NEAR(std::abs(q.z()), 0.07406844364750122, 1e-12);
  const auto r = load_motion_plan_request(p->request, m);
  EXPECT_DOUBLE_EQ(r.start[3], -2.356);
  EXPECT_DOUBLE_EQ(r.goal[0], 0.4534448383669427);
  EXPECT_DOUBLE_EQ(r.goal[6], -0.1898611792470702);
}

// UR5 objects with a top-level pose: the world pose of a primitive is pose * primitive_pose.
TEST(Mbm, Ur5ObjectPoseIsComposed) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto& problems = testing::MbmData::problems("ur5");
  ASSERT_EQ(problems.size(), 700u);
  const auto m = robot::load_urdf(shared_data() / "robots/ur5/ur5.urdf");
  int composed = 0;
  for (const auto& p : problems) {
    if (p.scene_name != "table_pick_ur5") continue;  // one scene type, to keep the test short
    (void)load_planning_scene(p.scene);
    (void)load_motion_plan_request(p.request, m);
    if (p.scene.filename() == "scene0067.yaml") {
      const Scene s = load_planning_scene(p.scene);
      const Shape& c = s.objects.at(s.find_object("Can1")).shapes.at(0);
      // pose: position [-0.0503, 0.1071, 0.0907], yaw from q = (0,0,0.98069,0.19559);
      // primitive_pose: position [0.85, 0, 0.8], identity.
      const Eigen::Quaterniond q(0.1955858457120305, 0, 0, 0.9806865844688148);
      const Vec3 expect = Vec3(-0.05026261276820105, 0.1071097159239131, 0.09072288144516473) +
                          q.normalized() * Vec3(0.85, 0, 0.8);
      EXPECT_NEAR((c.pose.translation() - expect).norm(), 0, 1e-12);
      ++composed;
    }
  }
  EXPECT_EQ(composed, 1);
}

// Bad files: message names the file, the line and the field.
class MbmBad : public ::testing::Test {
 protected:
  static std::string error_of(const std::string& yaml) {
    try {
      (void)parse_planning_scene(yaml, "bad.yaml");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

constexpr const char* kHead = "world:\n  collision_objects:\n    - id: thing\n";

TEST_F(MbmBad, UnknownShapeType) {
  const auto e = error_of(std::string(kHead) +
                          "      primitives:\n        - type: cone\n          dimensions: [1, 2]\n"
                          "      primitive_poses:\n        - position: [0, 0, 0]\n"
                          "          orientation: [0, 0, 0, 1]\n");
  EXPECT_NE(e.find("bad.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("unsupported primitive type 'cone'"), std::string::npos) << e;
  EXPECT_NE(e.find("primitives[0].type"), std::string::npos) << e;
}

TEST_F(MbmBad, MissingDimensions) {
  const auto e = error_of(std::string(kHead) +
                          "      primitives:\n        - type: box\n"
                          "      primitive_poses:\n        - position: [0, 0, 0]\n"
                          "          orientation: [0, 0, 0, 1]\n");
  EXPECT_NE(e.find("primitives[0].dimensions"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST_F(MbmBad, NanPosition) {
  const auto e =
      error_of(std::string(kHead) +
               "      primitives:\n        - type: box\n          dimensions: [1, 1, 1]\n"
               "      primitive_poses:\n        - position: [0, .nan, 0]\n"
               "          orientation: [0, 0, 0, 1]\n");
  EXPECT_NE(e.find("primitive_poses[0].position[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("NaN"), std::string::npos) << e;
  EXPECT_NE(e.find("bad.yaml:8"), std::string::npos) << e;
}

TEST_F(MbmBad, WrongDimensionCountPosesAndQuaternion) {
  EXPECT_NE(error_of(std::string(kHead) +
                     "      primitives:\n        - type: cylinder\n          dimensions: [1]\n"
                     "      primitive_poses:\n        - position: [0, 0, 0]\n"
                     "          orientation: [0, 0, 0, 1]\n")
                .find("[height, radius]"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) +
                     "      primitives:\n        - type: sphere\n          dimensions: [1]\n")
                .find("primitive_poses"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) +
                     "      primitives:\n        - type: sphere\n          dimensions: [1]\n"
                     "      primitive_poses:\n        - position: [0, 0, 0]\n"
                     "          orientation: [0, 0, 0, 0]\n")
                .find("zero quaternion"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) +
                     "      primitives:\n        - type: sphere\n          dimensions: [-1]\n"
                     "      primitive_poses:\n        - position: [0, 0, 0]\n"
                     "          orientation: [0, 0, 0, 1]\n")
                .find("negative"),
            std::string::npos);
  EXPECT_NE(error_of("world: [1, 2\n").find("malformed YAML"), std::string::npos);
  EXPECT_NE(
      error_of(std::string(kHead) + "      pose: {position: [0, 0], orientation: [0, 0, 0, 1]}\n")
          .find("expected 3 numbers"),
      std::string::npos);
}

TEST_F(MbmBad, MapStylePosesAndMeshes) {
  const Scene s = parse_planning_scene(
      std::string(kHead) +
          "      pose: {position: {x: 1, y: 0, z: 0}, orientation: {x: 0, y: 0, z: 0, w: 2}}\n"
          "      meshes:\n        - vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n"
          "          triangles: [{vertex_indices: [0, 1, 2]}]\n"
          "      mesh_poses: [{position: [0, 0, 1], orientation: [0, 0, 0, 1]}]\n",
      "ok.yaml");
  ASSERT_EQ(s.num_shapes(), 1u);
  EXPECT_EQ(s.objects[0].shapes[0].kind, Shape::Kind::kMesh);
  EXPECT_NEAR((s.objects[0].shapes[0].pose.translation() - Vec3(1, 0, 1)).norm(), 0, 1e-15);
  EXPECT_NE(error_of(std::string(kHead) +
                     "      meshes:\n        - vertices: [[0, 0, 0]]\n"
                     "          triangles: [[0, 1, 2]]\n"
                     "      mesh_poses: [{position: [0, 0, 1], orientation: [0, 0, 0, 1]}]\n")
                .find("out of range"),
            std::string::npos);
}

TEST(MbmRequest, BadRequests) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = panda();
  auto err = [&](const std::string& y) {
    try {
      (void)parse_motion_plan_request(y, "req.yaml", m);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string start =
      "start_state:\n  joint_state:\n    name: [panda_joint1, panda_joint2, panda_joint3, "
      "panda_joint4, panda_joint5, panda_joint6, panda_joint7]\n    position: [0, 0, 0, 0, 0, "
      "0, 0]\n";
  std::string goal = "goal_constraints:\n  - joint_constraints:\n";
  for (int i = 1; i <= 7; ++i)
    goal += "      - {joint_name: panda_joint" + std::to_string(i) + ", position: 0.1}\n";
  EXPECT_EQ(err(start + goal), "");
  EXPECT_NE(err(goal).find("start_state"), std::string::npos);
  EXPECT_NE(err(start).find("goal_constraints"), std::string::npos);
  std::string bad_goal = goal;
  bad_goal.replace(bad_goal.find("panda_joint7"), 12, "elbow_joint");
  EXPECT_NE(err(start + bad_goal).find("'elbow_joint' is not in robot"), std::string::npos);
  // A goal that leaves a joint out keeps it at the start value.
  std::string short_goal = goal.substr(0, goal.rfind("      - "));
  EXPECT_EQ(err(start + short_goal), "");
  const auto partial = parse_motion_plan_request(start + short_goal, "r.yaml", m);
  EXPECT_EQ(partial.goal[6], 0.0);
  EXPECT_EQ(partial.goal[5], 0.1);
  EXPECT_EQ(partial.goal_joints, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_NE(err(start + "goal_constraints:\n  - joint_constraints: []\n").find("no moving joint"),
            std::string::npos);
  std::string nan_start = start;
  nan_start.replace(nan_start.find("[0, 0, 0, 0"), 4, "[0, .nan");
  EXPECT_NE(err(nan_start + goal).find("position[1]"), std::string::npos);
  EXPECT_NE(err(start.substr(0, start.find("    position")) + "    position: [0]\n" + goal)
                .find("1 positions for 7 names"),
            std::string::npos);
}

}  // namespace
}  // namespace pickplan::collision
