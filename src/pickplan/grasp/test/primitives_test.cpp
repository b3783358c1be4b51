// The `primitives` planner: force-closure grasps on analytic boxes and cylinders, the rules
// (widths that fit, approach directions per primitive kind, preshapes per kind for an
// articulated hand), the stats it records, an object no primitive of which fits the hand, and
// the YCB tomato soup can fitted as one cylinder of its size.
#include "pickplan/geometry/primitives.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cstdlib>
#include <new>
#include <nlohmann/json.hpp>

#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "test_support.hpp"

#include "allocation_counter.hpp"

namespace pickplan::grasp {
namespace {

const hand::HandModel& franka() {
  static const hand::HandModel h = hand::load_hand_by_name("franka_hand");
  return h;
}

const Eigen::Matrix3d kTurn =
    Eigen::AngleAxisd(0.5, Vec3(0.2, 0.9, -0.3).normalized()).toRotationMatrix();

PlanResult plan(const ObjectContext& obj, const hand::HandModel& h, int n, bool record = false,
                long max_candidates = 1000000) {
  PlanSettings s;
  s.n = n;
  s.max_candidates = max_candidates;
  s.budget_s = 10;
  s.seed = 1;
  s.record_candidates = record;
  return plan_grasps("primitives", obj, h, s);
}

TEST(PrimitivesPlanner, BoxAndCylinderGiveManyForceClosureGrasps) {
  const ObjectContext box(
      geometry::make_box(Vec3(0.04, 0.05, 0.12), 2).transformed(kTurn, Vec3::Zero()));
  const ObjectContext cyl(geometry::make_cylinder(0.03, 0.12, 48).transformed(kTurn, Vec3::Zero()));
  for (const ObjectContext* obj : {&box, &cyl}) {
    const auto r = plan(*obj, franka(), 20);
    EXPECT_EQ(r.status, Status::kOk) << r.stats_json;
    EXPECT_EQ(r.distinct_fc, 20);
    EXPECT_GE(r.fc_ratio, 0.8) << r.candidates << " candidates, " << r.force_closure << " FC, "
                               << r.missed << " missed, " << r.collision_rejected
                               << " in collision; " << r.stats_json;
    for (std::size_t i = 0; i < r.grasps.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) EXPECT_TRUE(distinct(r.grasps[i].pose, r.grasps[j].pose));
  }
}

TEST(PrimitivesPlanner, BoxRulesCloseOnlyAcrossWidthsThatFit) {
  // 4 × 6 × 12 cm: only the 4 and 6 cm widths fit the 8 cm hand (rule widths ≤ 0.9 × 8 cm).
  const Vec3 size(0.04, 0.06, 0.12);
  const ObjectContext obj(geometry::make_box(size, 2));
  const auto r = plan(obj, franka(), 1000000, true, 200);
  ASSERT_EQ(r.records.size(), 200u);
  const auto stats = nlohmann::json::parse(r.stats_json);
  ASSERT_EQ(stats["primitives"].size(), 1u);
  EXPECT_EQ(stats["primitives"][0]["kind"], "box");
  EXPECT_TRUE(stats["whole_object"].is_null());  // not split: the one part is the object
  EXPECT_EQ(stats["rules_blocked"], 0);
  EXPECT_EQ(stats["rules_not_antipodal"], 0);  // a box's faces all face the fingers
  // Faces ±x: 3 start points closing along y; ±y: 3 closing along x; ±z: 3 + 3 (x: 4 cm, so
  // its ±1 cm offsets count); each also turned by 180°.
  const std::size_t rules = stats["rules"].get<std::size_t>();
  EXPECT_EQ(rules, 48u);
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    const auto& c = r.records[i].candidate;
    // The closing axis of the hand at the candidate's roll.
    const Vec3 closing = candidate_tcp_pose(c, 0).linear().col(1);
    EXPECT_LT(std::abs(closing.z()), 0.2) << i << ": closes across the 12 cm length";
    if (i < rules) {
      // Exact rules: approach along a face normal, closing along a box edge.
      EXPECT_GT(c.approach.cwiseAbs().maxCoeff(), 1 - 1e-6) << i;
      EXPECT_GT(closing.cwiseAbs().maxCoeff(), 1 - 1e-6) << i;
      // Start point on the face the hand approaches.
      int k = 0;
      c.approach.cwiseAbs().maxCoeff(&k);
      EXPECT_NEAR(std::abs(c.start_point[k]), size[k] / 2, 1e-3) << i;
    }
  }
}

TEST(PrimitivesPlanner, CylinderSideRulesApproachTheAxisAndCloseAcrossIt) {
  const ObjectContext obj(geometry::make_cylinder(0.025, 0.1, 48));
  const auto r = plan(obj, franka(), 1000000, true, 300);
  int side = 0;
  for (std::size_t i = 0; i < r.records.size() && i < 300; ++i) {
    const auto& c = r.records[i].candidate;
    const Vec3 closing = candidate_tcp_pose(c, 0).linear().col(1);
    if (std::abs(c.approach.z()) < 0.5) {  // from the side (exact or tilted ≤ 25°)
      ++side;
      const Vec3 radial(c.start_point.x(), c.start_point.y(), 0);
      EXPECT_NEAR(radial.norm(), 0.025, 0.002) << i;
      EXPECT_GT(-c.approach.dot(radial.normalized()), 0.9) << i;  // toward the axis
      EXPECT_LT(std::abs(closing.z()), 0.2) << i;                 // across the diameter
    } else {
      EXPECT_GT(std::abs(c.approach.z()), 0.9) << i;  // onto a cap
    }
  }
  EXPECT_GT(side, 100);
}

TEST(PrimitivesPlanner, ArticulatedHandsGetAPreshapePerPrimitiveKind) {
  const auto barrett = hand::load_hand_by_name("barrett_bh8");
  PlanSettings s;
  s.n = 1000000;
  s.max_candidates = 5;
  s.record_candidates = true;
  const ObjectContext ball(geometry::make_icosphere(0.04, 3));
  const ObjectContext can(geometry::make_cylinder(0.03, 0.12, 48));
  const auto rb = plan_grasps("primitives", ball, barrett, s);
  const auto rc = plan_grasps("primitives", can, barrett, s);
  ASSERT_FALSE(rb.records.empty());
  ASSERT_FALSE(rc.records.empty());
  EXPECT_EQ(rb.records[0].candidate.preshape, "power_spherical");
  EXPECT_EQ(rb.records[0].candidate.grasp_type, "power_spherical");
  EXPECT_EQ(rc.records[0].candidate.preshape, "power_cylindrical");
  // A parallel jaw: its default preshape.
  const ObjectContext small_ball(geometry::make_icosphere(0.025, 3));
  const auto rf = plan(small_ball, franka(), 1, true);
  ASSERT_FALSE(rf.records.empty());
  EXPECT_EQ(rf.records[0].candidate.preshape, "open");
  EXPECT_EQ(rf.records[0].candidate.grasp_type, "power_parallel");
}

TEST(PrimitivesPlanner, KeepsProposingAfterTheRulesAndStaysDeterministic) {
  const ObjectContext obj(geometry::make_box(Vec3(0.03, 0.05, 0.07)));
  auto gen = make_generator("primitives");
  gen->prepare(obj, franka(), 3, Deadline());
  const auto rules = nlohmann::json::parse(gen->stats_json())["rules"].get<long>();
  GraspCandidate c;
  long count = 0;
  while (count < 5 * rules && gen->next(c)) ++count;
  EXPECT_EQ(count, 5 * rules);  // the jittered rules go on
  // Seed determinism including the jitter phase.
  auto a = make_generator("primitives"), b = make_generator("primitives");
  a->prepare(obj, franka(), 9, Deadline());
  b->prepare(obj, franka(), 9, Deadline());
  GraspCandidate ca, cb;
  for (long i = 0; i < 3 * rules; ++i) {
    ASSERT_TRUE(a->next(ca));
    ASSERT_TRUE(b->next(cb));
    ASSERT_EQ(ca.start_point, cb.start_point) << i;
    ASSERT_EQ(ca.approach, cb.approach) << i;
    ASSERT_EQ(ca.roll, cb.roll) << i;
  }
}

TEST(PrimitivesPlanner, NextDoesNotAllocate) {
  const ObjectContext obj(geometry::make_cylinder(0.02, 0.08, 32));
  auto gen = make_generator("primitives");
  gen->prepare(obj, hand::load_hand_by_name("barrett_bh8"), 5, Deadline());
  const auto rules = nlohmann::json::parse(gen->stats_json())["rules"].get<long>();
  ASSERT_GT(rules, 10);
  GraspCandidate c;
  c.grasp_type.reserve(32);
  c.preshape.reserve(32);
  const long before = g_allocations.load();
  for (long i = 0; i < 3 * rules; ++i) ASSERT_TRUE(gen->next(c));  // rules, then jitter
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(PrimitivesPlanner, NothingFitsTheHandGivesAnEmptyGenerator) {
  // A 20 cm ball: wider than the 8 cm hand opens, so there is no rule at all.
  const ObjectContext big(geometry::make_icosphere(0.1, 3));
  const auto r = plan(big, franka(), 10);
  EXPECT_EQ(r.candidates, 0);
  EXPECT_EQ(r.status, Status::kNoResult);
  const auto stats = nlohmann::json::parse(r.stats_json);
  EXPECT_EQ(stats["rules"], 0);
  EXPECT_EQ(stats["primitives"][0]["kind"], "sphere");
}

TEST(PrimitivesPlanner, DumbbellGraspsBothParts) {
  // A bar with a ball at its end: grasps on the bar (closing across 2.4 cm) and on the ball.
  const auto bar = geometry::make_cylinder(0.012, 0.1, 48);
  const auto ball =
      geometry::make_icosphere(0.03, 3).transformed(Eigen::Matrix3d::Identity(), {0, 0, 0.08});
  auto v = bar.vertices();
  auto t = bar.triangles();
  const auto off = static_cast<std::uint32_t>(v.size());
  v.insert(v.end(), ball.vertices().begin(), ball.vertices().end());
  for (auto tri : ball.triangles()) t.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
  const ObjectContext obj(geometry::TriangleMesh(std::move(v), std::move(t)));
  const auto r = plan(obj, franka(), 30);
  EXPECT_EQ(r.distinct_fc, 30) << r.stats_json;
  const auto stats = nlohmann::json::parse(r.stats_json);
  ASSERT_EQ(stats["primitives"].size(), 2u) << r.stats_json;
  // The whole object is a rule source too (a cylinder around bar and ball, too wide here).
  ASSERT_FALSE(stats["whole_object"].is_null());
  EXPECT_EQ(stats["splits"], 1);
  EXPECT_LE(stats["rules_blocked"].get<int>() + stats["rules_not_antipodal"].get<int>(),
            stats["rules"].get<int>());
  int on_bar = 0, on_ball = 0;
  for (const auto& g : r.grasps) {
    const double z = g.start_point.z();
    on_bar += z < 0.045;
    on_ball += z >= 0.05;
  }
  EXPECT_GT(on_bar, 3);
  EXPECT_GT(on_ball, 3);
}

TEST(PrimitivesPlanner, TomatoSoupCanIsOneCylinderOfItsSize) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto file = ::pickplan::testing::shared_data() /
                    "objects/ycb/YcbTomatoSoupCan/textured_simple_reoriented.obj";
  const ObjectContext can(geometry::load_mesh(file).mesh);
  const auto r = plan(can, franka(), 20);
  const auto stats = nlohmann::json::parse(r.stats_json);
  ASSERT_GE(stats["primitives"].size(), 1u);
  const auto& p = stats["primitives"][0];
  EXPECT_EQ(p["kind"], "cylinder") << r.stats_json;
  // The can: 6.8 cm across, 10.2 cm tall (its mesh bounds); the first primitive is the can.
  const Vec3 ext = can.mesh.bounds().extent();
  std::vector<double> e = {ext.x(), ext.y(), ext.z()};
  std::sort(e.begin(), e.end());
  EXPECT_NEAR(2 * p["size_m"][0].get<double>(), 0.5 * (e[0] + e[1]), 0.05 * e[0]) << r.stats_json;
  EXPECT_NEAR(p["size_m"][2].get<double>(), e[2], 0.05 * e[2]) << r.stats_json;
  EXPECT_GT(p["area_m2"].get<double>(), 0.8 * can.mesh.total_area());
  EXPECT_EQ(r.distinct_fc, 20);
  EXPECT_GE(r.fc_ratio, 0.5);
}

}  // namespace
}  // namespace pickplan::grasp
