#include "pickplan/hand/closing.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "pickplan/core/rng.hpp"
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
      // On the surface (a contact on a pad's edge is a cut point: rounding puts it within
      // 1e-18 m of the triangle's plane, on either side), not inside.
      EXPECT_GT(bvh.signed_distance(c.point), -1e-15);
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

// A finely tessellated box (43,200 triangles: thousands under each pad, most of the tree
// pruned by the pad's prism) closes like the 12-triangle box from random poses: the same
// touches and travels (the exact first touch); with the pads square to a face, the same
// patches (the pad's overlap with the face, every hull corner compared). (Tilted pads touch a
// band within the tolerance whose sampled vertices depend on the tessellation.)
TEST(Closing, DenseBoxClosesLikeCoarseBox) {
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  const Vec3 size(0.03, 0.04, 0.05);
  const TriangleMesh coarse = geometry::make_box(size, 1), dense = geometry::make_box(size, 60);
  const MeshBvh bc(coarse), bd(dense);
  ClosingSettings s;
  s.max_patch_points = 100000;  // every hull corner
  Rng rng(5);
  int patches = 0, touched = 0;
  for (int t = 0; t < 400; ++t) {
    const Vec3 at(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02));
    const bool square = t % 2 == 0;
    Pose p = top_down(at);
    if (square) {  // closing along x or y, the pad turned about the closing axis
      p.linear() = p.linear() * Eigen::AngleAxisd((t % 4) * M_PI / 4, Vec3::UnitZ());
      p.linear() = p.linear() * Eigen::AngleAxisd(rng.uniform(-M_PI, M_PI), Vec3::UnitY());
    } else {
      const Eigen::Quaterniond q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1),
                                 rng.uniform(-1, 1));
      p.linear() = q.normalized().toRotationMatrix();
    }
    const auto rc = close_hand(h, coarse, bc, p, s);
    const auto rd = close_hand(h, dense, bd, p, s);
    ASSERT_EQ(rc.status, rd.status) << t;
    ASSERT_EQ(rc.collision, rd.collision) << t;
    ASSERT_EQ(rc.finger_touched, rd.finger_touched) << t;
    ASSERT_EQ(rc.finger_travel.size(), rd.finger_travel.size());
    for (std::size_t f = 0; f < rc.finger_travel.size(); ++f) {
      EXPECT_NEAR(rc.finger_travel[f], rd.finger_travel[f], 1e-12) << t;
      touched += rc.finger_touched[f];
    }
    if (!square) continue;
    for (int f = 0; f < static_cast<int>(rc.finger_touched.size()); ++f) {
      Vec3 lo[2], hi[2];
      int patch[2] = {0, 0};
      for (int m = 0; m < 2; ++m) {
        lo[m] = Vec3::Constant(1e9), hi[m] = Vec3::Constant(-1e9);
        for (const auto& c : (m == 0 ? rc : rd).contacts) {
          if (c.finger != f) continue;
          lo[m] = lo[m].cwiseMin(c.point), hi[m] = hi[m].cwiseMax(c.point);
          patch[m] += !c.soft;
        }
      }
      ASSERT_EQ(patch[0] > 0, patch[1] > 0) << t;
      if (patch[0] == 0) continue;
      ++patches;
      EXPECT_LT((lo[0] - lo[1]).cwiseAbs().maxCoeff(), 3e-9) << t;
      EXPECT_LT((hi[0] - hi[1]).cwiseAbs().maxCoeff(), 3e-9) << t;
      for (const auto& c : rd.contacts) {
        if (c.finger == f) {
          EXPECT_NEAR(c.normal.cwiseAbs().maxCoeff(), 1.0, 1e-12) << t;
        }
      }
    }
  }
  EXPECT_GE(touched, 300);
  EXPECT_GE(patches, 100);  // flat patches were compared, not only points
}

// OpenedHand (the planners' retreat steps) answers as opened_hand_collides and close_hand do,
// bit for bit, at random poses around a part: free, colliding and closing ones, the same pose
// tested and then closed, and poses closed without a test before.
TEST(Closing, OpenedHandAnswersAsOpenedHandCollidesAndCloseHand) {
  const TriangleMesh part = geometry::make_demo_bracket();
  const MeshBvh bvh(part);
  for (const char* name : {"franka_hand", "robotiq_2f85"}) {
    const HandModel h = load_hand(shipped_hands().at(name));
    OpenedHand opened(h, h.default_preshape);
    ClosingSettings cs;
    cs.preshape = h.default_preshape;
    Rng rng(11);
    int collided = 0, closed_ok = 0;
    for (int i = 0; i < 400; ++i) {
      Pose p = Pose::Identity();
      const Eigen::Quaterniond q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1),
                                 rng.uniform(-1, 1));
      p.linear() = q.normalized().toRotationMatrix();
      const Vec3 c = part.bounds().center();
      p.translation() = c + Vec3(rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06),
                                 rng.uniform(-0.06, 0.06));
      const bool hit = opened_hand_collides(h, part, bvh, p, h.default_preshape);
      collided += hit;
      if (i % 3 != 2) {
        ASSERT_EQ(opened.collides(part, bvh, p), hit) << name << " pose " << i;
      }
      const ClosingResult a = close_hand(h, part, bvh, p, cs);
      const ClosingResult b = opened.close(part, bvh, p, cs);
      ASSERT_EQ(a.collision, hit);
      ASSERT_EQ(b.collision, a.collision) << name << " pose " << i;
      ASSERT_EQ(b.collision_link, a.collision_link);
      ASSERT_EQ(b.status, a.status);
      ASSERT_EQ(b.q, a.q);
      ASSERT_EQ(b.contacts.size(), a.contacts.size());
      for (std::size_t k = 0; k < a.contacts.size(); ++k) {
        ASSERT_EQ(b.contacts[k].point, a.contacts[k].point);
        ASSERT_EQ(b.contacts[k].normal, a.contacts[k].normal);
      }
      closed_ok += !a.collision && a.status == Status::kOk;
    }
    EXPECT_GT(collided, 20) << name;  // the sample has both kinds, and closings that touch
    EXPECT_LT(collided, 380) << name;
    EXPECT_GT(closed_ok, 5) << name;
  }
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  EXPECT_THROW(OpenedHand(h, "no_such_preshape"), InputError);
}

}  // namespace
}  // namespace pickplan::hand

namespace pickplan::hand {
namespace {

// The CGAL blade (16k triangles in ~100 flat facets, a 0.3 mm sheet at 6 cm): closing with its
// planar patches taken whole gives what the triangle-by-triangle sweep gives, from random poses
// around the part: the same touches and travels, the same patch contacts.
TEST(Closing, PlanarPatchesCloseLikeTriangleByTriangleOnTheBlade) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  auto mesh = geometry::load_mesh(pickplan::testing::shared_data() / "objects/cgal/blade.off").mesh;
  const Vec3 ext = mesh.bounds().max - mesh.bounds().min;
  mesh = mesh.scaled(0.06 / ext.maxCoeff());
  const MeshBvh bvh(mesh);
  ASSERT_GT(bvh.num_planar_patches(), 100u);
  const HandModel h = load_hand(shipped_hands().at("franka_hand"));
  ClosingSettings on, off;
  off.use_planar_patches = false;
  on.max_patch_points = off.max_patch_points = 100000;
  Rng rng(3);
  int touched = 0, compared = 0;
  int patches = 0;
  for (int t = 0; t < 600; ++t) {
    Pose p = Pose::Identity();
    const Eigen::Quaterniond q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1),
                               rng.uniform(-1, 1));
    p.linear() = q.normalized().toRotationMatrix();
    if (t % 2 == 0) {  // closing across the sheet (object z), pads square to its faces
      p.linear() = Eigen::AngleAxisd(rng.uniform(-M_PI, M_PI), Vec3::UnitZ()).toRotationMatrix() *
                   Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
    }
    // The TCP at a random vertex of the part (the pads close over its rim and faces).
    p.translation() = mesh.vertices()[rng.uniform_int(mesh.num_vertices())] +
                      Vec3(rng.uniform(-2e-3, 2e-3), rng.uniform(-2e-3, 2e-3), 0);
    const auto a = close_hand(h, mesh, bvh, p, on);
    const auto b = close_hand(h, mesh, bvh, p, off);
    ASSERT_EQ(a.status, b.status) << t;
    ASSERT_EQ(a.finger_touched, b.finger_touched) << t;
    ASSERT_EQ(a.collision, b.collision) << t;
    for (std::size_t f = 0; f < a.finger_travel.size(); ++f) {
      ASSERT_NEAR(a.finger_travel[f], b.finger_travel[f], 1e-12) << t;
      touched += a.finger_touched[f];
    }
    ASSERT_EQ(a.contacts.size(), b.contacts.size()) << t;
    for (std::size_t k = 0; k < a.contacts.size(); ++k) {
      EXPECT_LT((a.contacts[k].point - b.contacts[k].point).norm(), 1e-9) << t << " " << k;
      EXPECT_GT(a.contacts[k].normal.dot(b.contacts[k].normal), 1 - 1e-9) << t << " " << k;
      EXPECT_EQ(a.contacts[k].soft, b.contacts[k].soft) << t;
      patches += !a.contacts[k].soft;
    }
    compared += !a.contacts.empty();
  }
  EXPECT_GE(touched, 800);
  EXPECT_GE(compared, 500);
  EXPECT_GE(patches, 1000);  // flat patches (taken whole) were compared, not only points
}

// A rotation whose z axis (the approach) is (±tilt, ±tilt, side) normalized, random roll.
Pose tilted_pose(Rng& rng, double tilt, double side) {
  const Vec3 z = Vec3(rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt), side).normalized();
  const Vec3 x = z.unitOrthogonal();
  Pose p = Pose::Identity();
  p.linear().col(0) = x;
  p.linear().col(1) = z.cross(x);
  p.linear().col(2) = z;
  p.linear() = p.linear() * Eigen::AngleAxisd(rng.uniform(-M_PI, M_PI), Vec3::UnitZ());
  return p;
}

// The Barrett hand approaching the blade (its real size: 13 cm, the palm covers it) mostly
// face-on, from both sides: the palm's sweep with patches taken whole (facing ones with their
// touches, facing-away ones for their first point only) stops where the triangle-by-triangle
// sweep stops and gives the same contacts, with the planner's 0.5 mm patch tolerance.
TEST(Closing, PlanarPatchesApproachLikeTriangleByTriangleOnTheBlade) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  auto mesh = geometry::load_mesh(pickplan::testing::shared_data() / "objects/cgal/blade.off").mesh;
  ASSERT_NEAR(mesh.bounds().max.y() - mesh.bounds().min.y(), 0.129, 1e-3);  // read in mm
  const MeshBvh bvh(mesh);
  const HandModel h = load_hand(shipped_hands().at("barrett_bh8"));
  ClosingSettings on, off;
  on.preshape = off.preshape = "power_cylindrical";
  on.patch_tolerance = off.patch_tolerance = 5e-4;
  off.use_planar_patches = false;
  const ApproachSettings as;
  Rng rng(8);
  int palm = 0, compared = 0;
  for (int t = 0; t < 200; ++t) {
    // Approach axis within 10 degrees of the sheet's normal, either side; random roll.
    Pose p = tilted_pose(rng, 0.17, t % 2 ? 1.0 : -1.0);
    const Vec3 z = p.linear().col(2);
    const Vec3 at = mesh.vertices()[rng.uniform_int(mesh.num_vertices())];
    p.translation() = at - 0.15 * z;
    const auto a = approach_and_close(h, mesh, bvh, p, on, as);
    const auto b = approach_and_close(h, mesh, bvh, p, off, as);
    ASSERT_EQ(a.status, b.status) << t;
    ASSERT_NEAR(a.approach_travel, b.approach_travel, 1e-12) << t;
    ASSERT_EQ(a.finger_touched, b.finger_touched) << t;
    ASSERT_EQ(a.contacts.size(), b.contacts.size()) << t;
    for (std::size_t k = 0; k < a.contacts.size(); ++k) {
      EXPECT_LT((a.contacts[k].point - b.contacts[k].point).norm(), 1e-9) << t << " " << k;
      EXPECT_GT(a.contacts[k].normal.dot(b.contacts[k].normal), 1 - 1e-9) << t << " " << k;
      palm += a.contacts[k].finger < 0;
    }
    compared += !a.contacts.empty();
  }
  EXPECT_GE(compared, 150);
  EXPECT_GE(palm, 300);  // the palm's patch contacts were compared

  // An open sheet (a box's subdivided top face), approached from either side: from below
  // every patch faces away from the palm, and the first point of a facing-away patch stops the
  // palm where the triangles' corners do.
  const TriangleMesh box = geometry::make_box(Vec3(0.03, 0.04, 0.02), 6);
  std::vector<geometry::Tri> top;
  for (std::size_t f = 0; f < box.num_triangles(); ++f) {
    if (box.face_normal(f).z() > 0.5) top.push_back(box.triangles()[f]);
  }
  const TriangleMesh sheet(box.vertices(), top);
  const MeshBvh sbvh(sheet);
  ASSERT_GE(sbvh.num_planar_patches(), 1u);
  int stopped = 0;
  for (int t = 0; t < 100; ++t) {
    Pose p = tilted_pose(rng, 0.1, t % 2 ? 1.0 : -1.0);
    const Vec3 z = p.linear().col(2);
    p.translation() = Vec3(rng.uniform(-0.005, 0.005), rng.uniform(-0.005, 0.005), 0.01) - 0.2 * z;
    const auto a = approach_and_close(h, sheet, sbvh, p, on, as);
    const auto b = approach_and_close(h, sheet, sbvh, p, off, as);
    ASSERT_EQ(a.status, b.status) << t;
    ASSERT_NEAR(a.approach_travel, b.approach_travel, 1e-12) << t;
    ASSERT_EQ(a.contacts.size(), b.contacts.size()) << t;
    stopped += a.approach_travel > 0.2 && a.approach_travel < 0.3;
  }
  EXPECT_GE(stopped, 80);
}

}  // namespace
}  // namespace pickplan::hand
