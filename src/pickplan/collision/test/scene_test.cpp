#include "pickplan/collision/scene.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "pickplan/core/error.hpp"
#include "test_support.hpp"

namespace pickplan::collision {
namespace {

TEST(Scene, ValidateRejectsBadShapes) {
  EXPECT_NO_THROW(validate(Shape::box(Vec3(1, 2, 3)), "ok"));
  EXPECT_THROW(validate(Shape::box(Vec3(1, -2, 3)), "b"), InputError);
  EXPECT_THROW(validate(Shape::sphere(std::numeric_limits<double>::quiet_NaN()), "s"), InputError);
  Pose skew = Pose::Identity();
  skew.linear()(0, 1) = 0.5;
  EXPECT_THROW(validate(Shape::cylinder(0.1, 0.2, skew), "c"), InputError);
  EXPECT_THROW(validate(Shape::triangle_mesh(nullptr), "m"), InputError);
  try {
    validate(Shape::capsule(-1, 1), "scene.yaml: object cup");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.yaml: object cup: radius"), std::string::npos);
  }
}

TEST(Scene, FindAndCount) {
  Scene s;
  s.objects.push_back({"table", {Shape::box(Vec3(1, 1, 0.1)), Shape::sphere(0.1)}});
  s.attached.push_back({"cup", 3, {Shape::cylinder(0.04, 0.1)}, {}});
  EXPECT_EQ(s.find_object("table"), 0);
  EXPECT_EQ(s.find_object("chair"), -1);
  EXPECT_EQ(s.num_shapes(), 3u);
}

TEST(Scene, PandaAdjacencyAndAcm) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = robot::load_urdf(::pickplan::testing::shared_data() / "robots/panda/panda.urdf");
  const auto adj = adjacent_link_pairs(m);
  auto has = [&](const char* a, const char* b) {
    int ia = m.find_link(a), ib = m.find_link(b);
    return std::find(adj.begin(), adj.end(), std::make_pair(std::min(ia, ib), std::max(ia, ib))) !=
           adj.end();
  };
  EXPECT_TRUE(has("panda_link0", "panda_link1"));
  EXPECT_TRUE(has("panda_link6", "panda_link7"));
  EXPECT_TRUE(has("panda_link7", "panda_hand"));  // through panda_link8 (no geometry)
  EXPECT_TRUE(has("panda_hand", "panda_leftfinger"));
  EXPECT_FALSE(has("panda_link0", "panda_link2"));
  EXPECT_FALSE(has("panda_leftfinger", "panda_rightfinger"));
  EXPECT_EQ(adj.size(), 10u);  // link0..7 chain (7), link7-hand, hand-two fingers

  auto acm = AllowedCollisionMatrix::from_names(m, {{"panda_link2", "panda_link0"}});
  EXPECT_TRUE(acm.allowed(m.find_link("panda_link0"), m.find_link("panda_link2")));
  EXPECT_TRUE(acm.allowed(m.find_link("panda_link2"), m.find_link("panda_link0")));
  EXPECT_FALSE(acm.allowed(m.find_link("panda_link0"), m.find_link("panda_link3")));
  try {
    (void)AllowedCollisionMatrix::from_names(m, {{"panda_link2", "panda_link99"}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'panda_link99' is not in robot"), std::string::npos);
  }
}

}  // namespace
}  // namespace pickplan::collision
