#include "pickplan/hand/closing.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "test_support.hpp"

namespace pickplan::hand {
namespace {

using geometry::MeshBvh;
using geometry::TriangleMesh;

// TCP with approach (z) pointing down −z of the object and closing along ±y of the object.
Pose top_down(const Vec3& at) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // z → −z, y → −y
  p.translation() = at;
  return p;
}

TEST(Closing, ParallelJawOnBoxGivesTwoPatches) {
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  const TriangleMesh box = geometry::make_box(Vec3(0.04, 0.04, 0.06), 2);
  const MeshBvh bvh(box);
  const auto r = close_hand(h, box, bvh, top_down(Vec3::Zero()));
  ASSERT_EQ(r.status, Status::kOk);
  EXPECT_FALSE(r.collision) << r.collision_link;
  ASSERT_EQ(r.finger_travel.size(), 2u);
  for (double t : r.finger_travel) EXPECT_NEAR(t, 0.02, 1e-12);  // 40 mm open → face at 20 mm
  EXPECT_NEAR(r.q[0], 0.02, 1e-12);
  // Each pad touches the side face over the overlap: a rectangular patch of 4 corners.
  EXPECT_EQ(r.contacts.size(), 8u);
  for (const auto& c : r.contacts) {
    EXPECT_FALSE(c.soft);
    EXPECT_NEAR(std::abs(c.point.y()), 0.02, 1e-12);
    EXPECT_NEAR(bvh.closest_point(c.point).distance, 0.0, 1e-4);
    EXPECT_NEAR(std::abs(c.normal.y()), 1.0, 1e-12);
    EXPECT_LT(c.normal.y() * c.point.y(), 0);  // pointing into the box
  }
}

TEST(Closing, CurvedSurfaceGivesSoftContactsAndNeverPenetrates) {
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  const TriangleMesh sphere = geometry::make_icosphere(0.03, 4);
  const MeshBvh bvh(sphere);
  for (double z : {-0.01, 0.0, 0.01}) {
    const auto r = close_hand(h, sphere, bvh, top_down(Vec3(0.002, 0.001, z)));
    ASSERT_EQ(r.status, Status::kOk);
    EXPECT_FALSE(r.collision);
    ASSERT_EQ(r.contacts.size(), 2u);
    for (const auto& c : r.contacts) {
      EXPECT_TRUE(c.soft);
      EXPECT_LE(bvh.closest_point(c.point).distance, 1e-4);
      EXPECT_FALSE(bvh.inside(c.point + 1e-6 * c.normal * 0));  // on the surface, not inside
    }
  }
}

TEST(Closing, ObjectTooWideOrPalmCollisionReported) {
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  const TriangleMesh wide = geometry::make_box(Vec3(0.04, 0.12, 0.06));
  const MeshBvh bvh(wide);
  auto r = close_hand(h, wide, bvh, top_down(Vec3::Zero()));
  EXPECT_TRUE(r.collision);  // 12 cm box between 8 cm jaws: the fingers start inside it
  const TriangleMesh tall = geometry::make_box(Vec3(0.04, 0.04, 0.2));
  const MeshBvh bvh2(tall);
  r = close_hand(h, tall, bvh2, top_down(Vec3::Zero()));
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.collision_link, "hand");  // 10 cm above the TCP: the palm hits it
  // Nothing between the jaws: no contact.
  r = close_hand(h, tall, bvh2, top_down(Vec3(0.5, 0, 0)));
  EXPECT_EQ(r.status, Status::kNoResult);
  EXPECT_TRUE(r.contacts.empty());
  EXPECT_THROW(close_hand(h, tall, bvh2, top_down(Vec3::Zero()), {.preshape = "nope"}), InputError);
}

TEST(Closing, YcbMustardBottle) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto mesh =
      geometry::load_mesh(pickplan::testing::shared_data() /
                          "objects/ycb/YcbMustardBottle/textured_simple_reoriented.obj")
          .mesh;
  const MeshBvh bvh(mesh);
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  const Vec3 c = mesh.bounds().center();
  int ok = 0;
  for (double yaw = 0; yaw < M_PI; yaw += M_PI / 8) {
    Pose p = top_down(Vec3(c.x(), c.y(), mesh.bounds().max.z() - 0.03));
    p.linear() = p.linear() * Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    const auto r = close_hand(h, mesh, bvh, p);
    if (r.status != Status::kOk || r.collision) continue;
    ++ok;
    for (const auto& k : r.contacts) {
      EXPECT_LE(bvh.closest_point(k.point).distance, 1e-4);
    }
  }
  EXPECT_GE(ok, 4);  // the cap fits between the jaws in most orientations
}

}  // namespace
}  // namespace pickplan::hand
