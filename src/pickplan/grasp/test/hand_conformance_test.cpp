// Conformance of every shipped hand: it loads, the grasp planners find force-closure grasps on a
// box, a sphere and a plate sized to its aperture, its contacts lie on the object's surface, and
// the medial planners' pre-check agrees with the driver's closing.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pickplan/geometry/primitives.hpp"
#include "pickplan/grasp/closing_prediction.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "bounded_settings.hpp"

namespace pickplan::grasp {
namespace {

using geometry::TriangleMesh;

class HandConformance : public ::testing::TestWithParam<std::string> {};

struct Shape {
  const char* name;
  TriangleMesh mesh;
};

// A box, a sphere and a plate whose gripped width is 60 % of the hand's opening (at most 8 cm);
// the plate is 45 % thick (the youBot gripper's jaws do not close below 42 % of its opening).
std::vector<Shape> shapes_for(const hand::HandModel& h) {
  const double w = std::min(0.6 * h.max_aperture, 0.08);
  return {{"box", geometry::make_box(Vec3(w, 1.2 * w, 1.6 * w), 2)},
          {"sphere", geometry::make_icosphere(0.5 * w, 3)},
          {"plate", geometry::make_box(Vec3(0.75 * w, 3 * w, 3 * w), 2)}};
}


TEST_P(HandConformance, ClosesOnBoxSphereAndPlateWithContactsOnTheSurface) {
  const hand::HandModel h = hand::load_hand_by_name(GetParam());
  ASSERT_GT(h.max_aperture, 0) << GetParam();
  ASSERT_GE(h.kinematics.dof(), 1);
  ASSERT_FALSE(h.closing.empty());
  for (const auto& shape : shapes_for(h)) {
    const ObjectContext obj(shape.mesh);
    const auto r = plan_grasps("medial-grid", obj, h, testing::bounded(1, 400, 10));
    EXPECT_GE(r.distinct_fc, 3) << GetParam() << " on the " << shape.name << ": " << r.stats_json;
    // The planner's pre-checks predict the driver: most emitted candidates close to force
    // closure.
    EXPECT_GE(r.fc_ratio, 0.5) << GetParam() << " on the " << shape.name << ": " << r.stats_json;
    for (const auto& g : r.grasps) {
      ASSERT_GE(g.contacts.size(), 2u);
      for (const auto& c : g.contacts) {
        const auto cp = obj.bvh.closest_point(c.point);
        EXPECT_LT((cp.point - c.point).norm(), 1e-4)
            << GetParam() << " on the " << shape.name << ": contact off the surface";
      }
    }
  }
}

// For articulated hands the medial planners' pre-check runs the driver's approach and closing:
// its verdict and depth are the driver's for every candidate the planner emits.
TEST_P(HandConformance, PredictionAgreesWithTheClosing) {
  const hand::HandModel h = hand::load_hand_by_name(GetParam());
  for (const auto& shape : shapes_for(h)) {
    const ObjectContext obj(shape.mesh);
    const auto r = plan_grasps("medial", obj, h, testing::bounded(2, 30));
    std::size_t compared = 0;
    for (const auto& rec : r.records) {
      const auto p = predict_articulated_closing(obj, h, h.default_preshape, rec.candidate);
      if (!p.modelled) break;  // parallel jaws: their exact pad sweeps, no closing to predict
      ++compared;
      EXPECT_EQ(p.fail == PredictedClosing::Fail::kNone, rec.force_closure)
          << GetParam() << " on the " << shape.name;
      const Pose at = candidate_tcp_pose(rec.candidate, rec.candidate.depth);
      EXPECT_LT((rec.pose.translation() - at.translation()).norm(), 2e-3)
          << GetParam() << " on the " << shape.name;
    }
    if (places_by_approach(h)) {
      EXPECT_EQ(compared, 30u) << GetParam() << " on the " << shape.name;
    }
  }
}

std::vector<std::string> shipped_hand_names() {
  std::vector<std::string> out;
  for (const auto& [name, path] : hand::shipped_hands()) out.push_back(name);
  return out;
}

INSTANTIATE_TEST_SUITE_P(ShippedHands, HandConformance, ::testing::ValuesIn(shipped_hand_names()),
                         [](const auto& info) { return info.param; });

TEST(HandConformanceSuite, CoversEveryShippedHand) {
  EXPECT_GE(shipped_hand_names().size(), 6u);
}

}  // namespace
}  // namespace pickplan::grasp
