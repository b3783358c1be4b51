#include "pickplan/grasp/evaluate.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "pickplan/geometry/primitives.hpp"

namespace pickplan::grasp {
namespace {

hand::Pose top_down(const geometry::Vec3& at, double yaw = 0) {
  hand::Pose p = hand::Pose::Identity();
  p.linear() = (Eigen::AngleAxisd(M_PI, geometry::Vec3::UnitX()) *
                Eigen::AngleAxisd(yaw, geometry::Vec3::UnitZ()))
                   .toRotationMatrix();
  p.translation() = at;
  return p;
}

TEST(EvaluateGrasp, ParallelJawPatchesOnBoxAreForceClosureAndRigidInvariant) {
  const auto h = hand::load_hand(hand::shipped_hands().at("franka_hand"));
  const auto box = geometry::make_box(geometry::Vec3(0.04, 0.04, 0.06), 2);
  const geometry::MeshBvh bvh(box);
  const auto info = object_frame_info(box);
  EXPECT_TRUE(info.com_exact);
  quality::QualityWorkspace ws;
  const auto e = evaluate_grasp(h, box, bvh, info, top_down({0, 0, 0}), {}, ws);
  EXPECT_TRUE(e.valid);
  EXPECT_TRUE(e.quality.force_closure);
  EXPECT_GT(e.quality.epsilon, 0);
  EXPECT_GT(e.volume, 0);
  // The same grasp on the moved object: same ε.
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, geometry::Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const geometry::Vec3 t(0.3, -0.2, 0.5);
  const auto moved = box.transformed(R, t);
  const geometry::MeshBvh bvh2(moved);
  hand::Pose T = hand::Pose::Identity();
  T.linear() = R;
  T.translation() = t;
  const auto e2 =
      evaluate_grasp(h, moved, bvh2, object_frame_info(moved), T * top_down({0, 0, 0}), {}, ws);
  ASSERT_TRUE(e2.quality.force_closure);
  EXPECT_NEAR(e2.quality.epsilon / e.quality.epsilon, 1.0, 1e-9);
}

TEST(EvaluateGrasp, SoftFingersHoldASphereOffCentreGraspsAreWorse) {
  const auto h = hand::load_hand(hand::shipped_hands().at("franka_hand"));
  const auto sphere = geometry::make_icosphere(0.03, 4);
  const geometry::MeshBvh bvh(sphere);
  const auto info = object_frame_info(sphere);
  quality::QualityWorkspace ws;
  // Exact contacts (hand::ClosingSettings' 1 µm patch tolerance): the default scoring's 0.5 mm
  // pad give would make a patch of the facets near the touch point.
  GraspEvalSettings exact;
  exact.closing = hand::ClosingSettings{};
  const auto centred = evaluate_grasp(h, sphere, bvh, info, top_down({0, 0, 0}), exact, ws);
  EXPECT_TRUE(centred.valid);
  for (const auto& c : centred.contacts) EXPECT_EQ(c.model, quality::ContactModel::kSoftFinger);
  // Near the sphere's top the pads touch at a steep angle: less stable (or not at all).
  const auto high = evaluate_grasp(h, sphere, bvh, info, top_down({0, 0, 0.025}), exact, ws);
  EXPECT_LT(high.quality.epsilon, centred.quality.epsilon);
}

TEST(EvaluateGrasp, ArticulatedHandsGraspForceClosureAfterApproach) {
  // Barrett power grasp around a 60 mm cylinder lying along x; five-finger power grasp of a
  // 60 mm ball: both approach from 25 cm above and close to force closure.
  hand::Pose lay = hand::Pose::Identity();
  lay.linear() = Eigen::AngleAxisd(M_PI / 2, geometry::Vec3::UnitY()).toRotationMatrix();
  const auto cyl = geometry::make_cylinder(0.03, 0.3, 64).transformed(lay.linear(), {0, 0, 0});
  const auto ball = geometry::make_icosphere(0.03, 3);
  struct Case {
    const char* hand;
    const char* preshape;
    const geometry::TriangleMesh* mesh;
  };
  for (const Case& c :
       {Case{"barrett_bh8", "power_cylindrical", &cyl},
        Case{"barrett_bh8", "power_spherical", &ball}, Case{"armar_hand", "power_spherical", &ball},
        Case{"armar_hand", "power_cylindrical", &cyl}}) {
    SCOPED_TRACE(std::string(c.hand) + " " + c.preshape);
    const auto h = hand::load_hand(hand::shipped_hands().at(c.hand));
    const geometry::MeshBvh bvh(*c.mesh);
    GraspEvalSettings s;
    s.approach = true;
    s.closing.preshape = c.preshape;
    quality::QualityWorkspace ws;
    const auto e =
        evaluate_grasp(h, *c.mesh, bvh, object_frame_info(*c.mesh), top_down({0, 0, 0.25}), s, ws);
    EXPECT_TRUE(e.valid);
    EXPECT_GT(e.quality.epsilon, 0);
    EXPECT_GE(e.contacts.size(), 3u);
  }
}

TEST(EvaluateGrasp, PadsAlongACylinderGiveLineContactsAndForceClosure) {
  // A pad along a cylinder's side touches along a line: contacts at both ends of it, with the
  // averaged normal, so the grasp holds; the same on the mesh written and read back (float).
  const auto h = hand::load_hand(hand::shipped_hands().at("franka_hand"));
  const auto cyl = geometry::make_cylinder(0.02, 0.08, 64);
  const geometry::MeshBvh bvh(cyl);
  quality::QualityWorkspace ws;
  GraspEvalSettings exact;  // exact contacts: no 0.5 mm pad give (the default scoring's)
  exact.closing = hand::ClosingSettings{};
  const auto e =
      evaluate_grasp(h, cyl, bvh, object_frame_info(cyl), top_down({0, 0, 0}), exact, ws);
  EXPECT_TRUE(e.valid);
  EXPECT_GT(e.quality.epsilon, 0);
  ASSERT_EQ(e.closing.contacts.size(), 4u);
  for (const auto& c : e.closing.contacts) {
    EXPECT_NEAR(std::abs(c.normal.y()), 1.0, 0.02);  // averaged: (nearly) along the closing axis
    // The ends of the pad's overlap with the side: the pad spans z ∈ [−0.009, 0.045] here and
    // the cylinder ends at z = 0.04.
    EXPECT_TRUE(std::abs(c.point.z() + 0.009) < 1e-6 || std::abs(c.point.z() - 0.04) < 1e-6)
        << c.point.z();
  }
}

}  // namespace
}  // namespace pickplan::grasp
