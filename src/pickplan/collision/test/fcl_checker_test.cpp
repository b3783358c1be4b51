#include "pickplan/collision/fcl_checker.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "mbm_data.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/core/error.hpp"
#include "robot_data.hpp"

namespace pickplan::collision {
namespace {

// A one-joint arm: base box at the origin, a 1 m long box link rotating about z.
constexpr const char* kArm = R"(<robot name="arm">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.6 0 0"/><geometry><box size="0.8 0.1 0.1"/></geometry></collision></link>
  <link name="tip"><collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/></joint>
  <joint name="k" type="prismatic"><parent link="arm"/><child link="tip"/><axis xyz="-1 0 0"/>
    <origin xyz="1.1 0 0"/><limit lower="0" upper="1.2" effort="1" velocity="1"/></joint>
</robot>)";

robot::RobotModel arm() { return robot::parse_urdf(kArm, "arm.urdf", "."); }

TEST(FclChecker, AnalyticArmVsSphere) {
  const auto m = arm();
  Scene s;
  Pose p = Pose::Identity();
  p.translation() = Vec3(0, 0.7, 0);  // on the +y axis, 0.7 m out
  s.objects.push_back({"ball", {Shape::sphere(0.1, p)}});
  FclChecker c(m, s);
  std::vector<double> q{0, 0};
  EXPECT_FALSE(c.in_collision(q));
  q[0] = std::numbers::pi / 2;  // arm now along +y through the ball
  EXPECT_TRUE(c.in_collision(q));
  EXPECT_EQ(c.first_contact(q).second, "ball/0");
  // Rotated by angle a the arm's axis passes the ball centre at distance 0.7 sin(π/2 - a);
  // the arm box is 0.05 thick, the ball 0.1: free iff 0.7 sin(δ) > 0.15 (δ = π/2 - a),
  // checked away from the edge (the box's corner effects are below 1 mm here).
  for (double delta : {0.1, 0.2, 0.25, 0.3}) {
    q[0] = std::numbers::pi / 2 - delta;
    EXPECT_EQ(c.in_collision(q), 0.7 * std::sin(delta) < 0.15 - 0.005) << delta;
  }
  // Distance: arm along x, the ball centre is 0.7 from the arm's axis, 0.65 from its side.
  q[0] = 0;
  auto d = c.distance(q);
  // Closest is the base box (half size 0.1): 0.7 - 0.1 - 0.1; the arm's side is 0.55 away.
  EXPECT_NEAR(d.distance, 0.5, 1e-6);
  EXPECT_EQ(d.body_a, "base");
  EXPECT_EQ(d.body_b, "ball/0");
  q[0] = std::numbers::pi / 2;
  EXPECT_EQ(c.distance(q).distance, 0);
}

TEST(FclChecker, SelfCollisionAndAcm) {
  const auto m = arm();
  // The tip slides back along the arm towards the base: at k = 1.2 its centre is at
  // x = -0.1 (1.1 - 1.2), inside the base box. tip-base are not adjacent (arm between).
  FclChecker c(m, Scene{});
  EXPECT_FALSE(c.in_collision(std::vector<double>{0, 0.5}));
  EXPECT_TRUE(c.in_collision(std::vector<double>{0, 1.2}));
  EXPECT_EQ(c.first_contact(std::vector<double>{0, 1.2}),
            std::make_pair(std::string("base"), std::string("tip")));
  const auto acm = AllowedCollisionMatrix::from_names(m, {{"tip", "base"}});
  FclChecker allowed(m, Scene{}, acm);
  EXPECT_FALSE(allowed.in_collision(std::vector<double>{0, 1.2}));
  CheckerSettings env_only;
  env_only.self_collision = false;
  FclChecker env(m, Scene{}, {}, env_only);
  EXPECT_FALSE(env.in_collision(std::vector<double>{0, 1.2}));
}

TEST(FclChecker, AttachedObjectMovesWithLink) {
  const auto m = arm();
  Scene s;
  Pose p = Pose::Identity();
  p.translation() = Vec3(0, 1.5, 0);
  s.objects.push_back({"ball", {Shape::sphere(0.1, p)}});
  // A 0.3 m long cylinder held at the arm's end, pointing further out (+x of the arm).
  Pose g = Pose::Identity();
  g.translation() = Vec3(1.2, 0, 0);
  g.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitY()).toRotationMatrix();
  s.attached.push_back({"rod", m.find_link("arm"), {Shape::cylinder(0.03, 0.6, g)}, {}});
  FclChecker c(m, s);
  std::vector<double> q{std::numbers::pi / 2, 0};  // arm along +y; rod spans y 0.9..1.5
  EXPECT_TRUE(c.in_collision(q));
  EXPECT_EQ(c.first_contact(q).first, "rod");
  q = {0, 0.5};  // tip pulled back to x = 0.6, clear of the rod
  EXPECT_FALSE(c.in_collision(q));
  // The rod overlaps the tip sphere (its centre at x = 1.1 on the arm): on the arm, but
  // the tip is another link, so that counts unless the tip is a touch link.
  s.objects.clear();
  FclChecker self(m, s);
  EXPECT_FALSE(self.in_collision(std::vector<double>{0, 0.5}))
      << self.first_contact(std::vector<double>{0, 0.5}).first << " "
      << self.first_contact(std::vector<double>{0, 0.5}).second;
  s.attached[0].shapes[0].pose.translation().x() = 1.1;
  FclChecker touching(m, s);
  EXPECT_TRUE(touching.in_collision(std::vector<double>{0, 0}));
  s.attached[0].touch_links = {m.find_link("tip")};
  FclChecker touch_ok(m, s);
  EXPECT_FALSE(touch_ok.in_collision(std::vector<double>{0, 0}));
}

TEST(FclChecker, BadInput) {
  const auto m = arm();
  FclChecker c(m, Scene{});
  EXPECT_THROW(c.in_collision(std::vector<double>{0}), InputError);
  EXPECT_THROW(c.in_collision(std::vector<double>{0, std::nan("")}), InputError);
  std::vector<std::uint8_t> out(2);
  EXPECT_THROW(c.in_collision_batch(std::vector<double>{0, 0, 0}, out), InputError);
  Scene s;
  s.attached.push_back({"x", 17, {Shape::sphere(0.1)}, {}});
  EXPECT_THROW(FclChecker(m, s), InputError);
  Scene bad;
  bad.objects.push_back({"neg", {Shape::sphere(-1)}});
  EXPECT_THROW(FclChecker(m, bad), InputError);
}

// Every MotionBenchMaker start and goal is a valid state: FCL with the SRDF's disabled
// pairs must call all 1400 free. Random configurations in the same scenes do collide.
TEST(FclChecker, MbmStartsAndGoalsAreFree) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = robot::load_urdf(testing::panda_dir() / "panda.urdf");
  const auto acm = testing::panda_acm(m);
  EXPECT_EQ(acm.size(), 34u);
  const auto& problems = testing::MbmData::problems("panda");
  ASSERT_EQ(problems.size(), 700u);
  const auto links = make_robot_bodies(m, acm);
  EXPECT_EQ(links.bodies.size(), 11u);
  EXPECT_EQ(links.self_pairs.size(), 55u - 34u);
  Rng rng(3);
  int random_hits = 0, random_total = 0;
  FclChecker c(m, links, Scene{});
  for (std::size_t i = 0; i < problems.size(); ++i) {
    c.set_scene(testing::MbmData::panda_scenes()[i]);
    const auto r = load_motion_plan_request(problems[i].request, m);
    EXPECT_FALSE(c.in_collision(r.start))
        << problems[i].scene << " start: " << c.first_contact(r.start).first << " / "
        << c.first_contact(r.start).second;
    EXPECT_FALSE(c.in_collision(r.goal))
        << problems[i].scene << " goal: " << c.first_contact(r.goal).first << " / "
        << c.first_contact(r.goal).second;
    if (i % 20 == 0)
      for (int k = 0; k < 10; ++k, ++random_total)
        random_hits += c.in_collision(robot::random_configuration(m, rng));
  }
  EXPECT_GT(random_hits, random_total / 10);
  EXPECT_LT(random_hits, random_total);
}

}  // namespace
}  // namespace pickplan::collision
