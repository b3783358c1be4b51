// The medial planners' geometric pre-checks (medial.cpp): what they promise about every
// candidate they emit, checked with independent ray casts and the exact closing simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pickplan/geometry/primitives.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/closing.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::grasp {
namespace {

const hand::HandModel& hand_named(const std::string& name) {
  static const hand::HandModel franka = hand::load_hand_by_name("franka_hand");
  static const hand::HandModel robotiq = hand::load_hand_by_name("robotiq_2f85");
  return name == "franka_hand" ? franka : robotiq;
}

// Up to n candidates straight from the generator (no driver).
std::vector<GraspCandidate> candidates(const std::string& planner, const ObjectContext& obj,
                                       const hand::HandModel& h, int n, std::uint64_t seed) {
  auto gen = make_generator(planner);
  gen->prepare(obj, h, seed, Deadline(30));
  std::vector<GraspCandidate> out;
  GraspCandidate c;
  while (static_cast<int>(out.size()) < n && gen->next(c)) out.push_back(c);
  return out;
}

class MedialPrechecks : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

// A box 4 × 6 × 12 cm: the jaws fit across its two smaller sizes. From each candidate's medial
// site (its start point, a ball centre inside the box) rays along the closing axis both ways
// leave the box through opposite faces (antipodal), the axis inside both friction cones.
TEST_P(MedialPrechecks, BoxCandidatesCloseAcrossOppositeFacesWithinTheFrictionCone) {
  const auto& [planner, hand_name] = GetParam();
  const auto& h = hand_named(hand_name);
  const ObjectContext box(geometry::make_box(Vec3(0.04, 0.06, 0.12), 2));
  const auto cands = candidates(planner, box, h, 150, 3);
  ASSERT_GE(cands.size(), 50u);
  const double cone_cos = std::cos(std::atan(h.friction));
  for (const auto& c : cands) {
    ASSERT_TRUE(box.bvh.inside(c.start_point)) << c.start_point.transpose();
    const Vec3 y = candidate_tcp_pose(c, c.depth).linear().col(1);
    geometry::Ray a, b;
    a.origin = b.origin = c.start_point;
    a.dir = y;
    b.dir = -y;
    const auto ha = box.rays.intersect(a), hb = box.rays.intersect(b);
    ASSERT_TRUE(ha.hit && hb.hit);
    EXPECT_LT(ha.normal.dot(hb.normal), -0.999) << "not opposite faces";
    EXPECT_GE(ha.normal.dot(y), cone_cos) << "closing outside the friction cone";
    EXPECT_GE(hb.normal.dot(-y), cone_cos) << "closing outside the friction cone";
  }
}

// A thin plate 6 × 5 cm × 4 mm: both sizes in the plane fit the jaws, but only a grasp across
// the plate's thickness holds; no candidate closes across its large extent.
TEST_P(MedialPrechecks, PlateCandidatesNeverCloseAcrossItsLargeExtent) {
  const auto& [planner, hand_name] = GetParam();
  const auto& h = hand_named(hand_name);
  const ObjectContext plate(geometry::make_box(Vec3(0.06, 0.05, 0.004), 2));
  const auto cands = candidates(planner, plate, h, 150, 5);
  ASSERT_GE(cands.size(), 20u);
  for (const auto& c : cands) {
    const Vec3 y = candidate_tcp_pose(c, c.depth).linear().col(1);
    EXPECT_GE(std::abs(y.z()), std::cos(std::atan(h.friction))) << y.transpose();
  }
}

// The pre-checks place the hand where the driver would: at the candidate's depth the opened
// hand is collision-free (exact closing simulation), and both pads reach the object.
TEST_P(MedialPrechecks, OpenedHandIsFreeAtTheCandidateDepthAndBothPadsTouch) {
  const auto& [planner, hand_name] = GetParam();
  const auto& h = hand_named(hand_name);
  for (const auto& mesh : {geometry::make_box(Vec3(0.04, 0.06, 0.12), 2),
                           geometry::make_cylinder(0.03, 0.1, 48), geometry::make_demo_bracket()}) {
    const ObjectContext obj(mesh);
    const auto cands = candidates(planner, obj, h, 100, 7);
    int touched = 0;
    for (const auto& c : cands) {
      const auto cl = hand::close_hand(h, obj.mesh, obj.bvh, candidate_tcp_pose(c, c.depth));
      EXPECT_FALSE(cl.collision) << cl.collision_link << " " << c.grasp_type << " object "
                                 << obj.mesh.num_triangles() << " triangles";
      touched += cl.status == Status::kOk;
    }
    EXPECT_GE(touched, 0.95 * static_cast<double>(cands.size()));
  }
}

// Most candidates that pass the pre-checks hold: on the box nearly all are force closure.
TEST_P(MedialPrechecks, BoxCandidatesAreForceClosure) {
  const auto& [planner, hand_name] = GetParam();
  const ObjectContext box(geometry::make_box(Vec3(0.04, 0.06, 0.12), 2));
  PlanSettings s;
  s.n = 1000000;
  s.max_candidates = 200;
  s.seed = 2;
  const auto r = plan_grasps(planner, box, hand_named(hand_name), s);
  EXPECT_GE(r.fc_ratio, 0.9) << r.stats_json;
}

INSTANTIATE_TEST_SUITE_P(MedialPlanners, MedialPrechecks,
                         ::testing::Combine(::testing::Values("medial", "medial-grid"),
                                            ::testing::Values("franka_hand", "robotiq_2f85")),
                         [](const auto& info) {
                           std::string n = std::get<0>(info.param) + "_" + std::get<1>(info.param);
                           for (auto& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// Articulated hands (approach to contact, then close): the Barrett-like hand is checked as a
// virtual jaw (its fingers stand in front of the palm), the five-finger hand (a flat open hand)
// by its approach line; both planners keep proposing and find force-closure grasps on a box.
TEST(MedialPrechecksArticulated, BothPlannersProposeAndHoldWithBothArticulatedHands) {
  const ObjectContext box(geometry::make_box(Vec3(0.05, 0.07, 0.12), 2));
  for (const char* hn : {"barrett_bh8", "armar_hand"}) {
    const auto h = hand::load_hand_by_name(hn);
    for (const char* planner : {"medial", "medial-grid"}) {
      EXPECT_GE(candidates(planner, box, h, 40, 1).size(), 40u) << hn << " " << planner;
      PlanSettings s;
      s.n = 1000000;
      s.max_candidates = 30;
      s.preshape = std::string(hn) == "barrett_bh8" ? "power_cylindrical" : "power_spherical";
      const auto r = plan_grasps(planner, box, h, s);
      EXPECT_GT(r.force_closure, 0) << hn << " " << planner << " " << r.stats_json;
    }
  }
}

// Articulated hands (the Barrett-like hand) are pre-checked by running the driver's approach
// and closing (grasp/medial_prediction.cpp): the first touch of that approach is where the
// driver's approach stops (the candidate's depth), and its contacts are force closure, so the
// closed hand is too (a box, a cylinder and a part smaller than the hand's spread, on which
// fingers 1 and 2 straddle the part).
class MedialBarrett : public ::testing::TestWithParam<std::string> {};

TEST_P(MedialBarrett, PredictedApproachStopsWhereTheDriverStopsAndClosesToForceClosure) {
  static const hand::HandModel barrett = hand::load_hand_by_name("barrett_bh8");
  static const hand::HandModel armar = hand::load_hand_by_name("armar_hand");
  const std::vector<geometry::TriangleMesh> meshes = {
      geometry::make_box(Vec3(0.05, 0.07, 0.12), 2), geometry::make_cylinder(0.03, 0.1, 48),
      geometry::make_box(Vec3(0.03, 0.04, 0.05), 2)};
  for (std::size_t m = 0; m < 2 * meshes.size(); ++m) {
    // The five-finger hand on the box and the cylinder (the small part is beyond its spread).
    if (m == 2 * meshes.size() - 1) break;
    const hand::HandModel& hand = m < meshes.size() ? barrett : armar;
    const ObjectContext obj(meshes[m % meshes.size()]);
    PlanSettings s;
    s.n = 1000000;
    s.max_candidates = 40;
    s.seed = 3;
    s.preshape = "power_cylindrical";
    s.record_candidates = true;
    const auto r = plan_grasps(GetParam(), obj, hand, s);
    ASSERT_GE(r.candidates, 20) << "mesh " << m << " " << r.stats_json;
    EXPECT_NE(r.settings_json.find("\"predict_closing\":true"), std::string::npos);
    long stopped_at_prediction = 0;
    for (const auto& rec : r.records) {
      ASSERT_FALSE(rec.collision_rejected) << "mesh " << m;
      const Pose predicted = candidate_tcp_pose(rec.candidate, rec.candidate.depth);
      stopped_at_prediction += (rec.pose.translation() - predicted.translation()).norm() < 2e-3;
    }
    // The approach stops where predicted (the capsules' conservative advancement is exact up
    // to the driver's tolerance), and the driver's closing from there is force closure.
    EXPECT_EQ(stopped_at_prediction, r.candidates) << "mesh " << m;
    EXPECT_EQ(r.force_closure, r.candidates) << "mesh " << m << " " << r.stats_json;
  }
}

INSTANTIATE_TEST_SUITE_P(MedialPlanners, MedialBarrett, ::testing::Values("medial", "medial-grid"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (auto& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// Parallel jaws keep their exact sweeps: no closing prediction.
TEST(MedialBarrett, ParallelJawsAreNotPredicted) {
  const ObjectContext box(geometry::make_box(Vec3(0.04, 0.06, 0.12), 2));
  PlanSettings s;
  s.max_candidates = 5;
  const auto r = plan_grasps("medial-grid", box, hand_named("franka_hand"), s);
  EXPECT_NE(r.settings_json.find("\"predict_closing\":false"), std::string::npos);
}

}  // namespace
}  // namespace pickplan::grasp
