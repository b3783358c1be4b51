// Physics sanity of the grasp simulation: a good antipodal grasp on a box holds, a grasp
// without force closure (by the analytic evaluation) fails, an object resting on a fixture
// stays put, verdicts repeat exactly, the budget holds, bad input is refused.
#include "pickplan/sim/grasp_sim.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/resting.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "sim_test_support.hpp"
#include "pickplan/grasp/evaluate.hpp"

namespace pickplan::sim {
namespace {

/// TCP pose with the approach (TCP z) pointing down the object frame's −z, fingers closing
/// along y, centred at `at`.
Pose top_down(const Vec3& at) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  p.translation() = at;
  return p;
}

const hand::HandModel& franka() {
  static const hand::HandModel h = hand::load_hand_by_name("franka_hand");
  return h;
}

bool force_closure(const hand::HandModel& h, const geometry::TriangleMesh& mesh, const Pose& tcp) {
  const geometry::MeshBvh bvh(mesh);
  quality::QualityWorkspace ws;
  const auto e = grasp::evaluate_grasp(h, mesh, bvh, grasp::object_frame_info(mesh), tcp,
                                       grasp::GraspEvalSettings{}, ws);
  return e.valid;
}

TEST(GraspSim, AntipodalGraspOnABoxHolds) {
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3);
  GraspSimulator sim(franka(), obj);
  const Pose tcp = top_down(Vec3(0, 0, 0.005));
  ASSERT_TRUE(force_closure(franka(), obj.mesh, tcp));
  const auto r = sim.simulate(tcp, franka().preshape("open"));
  EXPECT_TRUE(r.holds) << r.failed_phase << ": " << r.reason;
  EXPECT_EQ(r.fingers_gripping, 2);
  EXPECT_EQ(r.fingers_at_end, 2);
  EXPECT_LT(r.max_translation, 0.02);
  // The fingers closed onto the 40 mm sides: each finger moved about 20 mm of its 40 mm.
  ASSERT_EQ(r.closed_q.size(), 1u);
  EXPECT_NEAR(r.closed_q[0], 0.02, 0.002);
  EXPECT_NEAR(r.sim_time_s, 6.5, 1.0);
}

TEST(GraspSim, GraspWithoutForceClosureFails) {
  // A ball pinched by the pads' outer edges: the contact normals lean ~56° off the closing line,
  // outside μ = 0.5's 27° cones, so the ball squeezes out.
  SimObject ball;
  ball.name = "ball";
  ball.mesh = geometry::make_icosphere(0.03, 3);
  ball.mass = 0.2;
  GraspSimulator sim(franka(), ball);
  const Pose tcp = top_down(Vec3(0.035, 0, 0));
  ASSERT_FALSE(force_closure(franka(), ball.mesh, tcp));
  const auto r = sim.simulate(tcp, franka().preshape("open"));
  EXPECT_FALSE(r.holds);
  EXPECT_FALSE(r.failed_phase.empty());
  EXPECT_FALSE(r.reason.empty());
}

TEST(GraspSim, CentredGraspOnABallHolds) {
  SimObject ball;
  ball.name = "ball";
  ball.mesh = geometry::make_icosphere(0.03, 3);
  ball.mass = 0.2;
  GraspSimulator sim(franka(), ball);
  const auto r = sim.simulate(top_down(Vec3(0, 0, 0)), franka().preshape("open"));
  EXPECT_TRUE(r.holds) << r.failed_phase << ": " << r.reason;
}

TEST(GraspSim, HeavyObjectSlipsOutOfAWeakGrip) {
  // 70 N per finger with μ = 0.5 carries at most 70 N of weight; 12 kg weighs 118 N.
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.05), 12.0);
  GraspSimulator sim(franka(), obj);
  const auto r = sim.simulate(top_down(Vec3(0, 0, 0.005)), franka().preshape("open"));
  EXPECT_FALSE(r.holds);
  EXPECT_NE(r.failed_phase, "close");
}

TEST(GraspSim, SoftPadsYieldByTheirComplianceRigidFingersDoNot) {
  // Closing on the 40 mm sides of a box: a finger face touches at q = 20 mm + the 0.5 mm its
  // pad spheres stand proud; how far each finger went past that is how far its pad yielded
  // under the grip (most of its compliance, never more; rigid fingers: none).
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.04), 0.1);
  const double touch = 0.02 + 0.0005;
  const hand::HandModel soft = hand::load_hand_by_name("soft_gripper");
  ASSERT_GT(soft.pad_compliance, 0);
  SimSettings compliant;
  compliant.compliant_pads = true;
  const auto s =
      GraspSimulator(soft, obj, {}, compliant).simulate(top_down(Vec3::Zero()), soft.preshape("open"));
  ASSERT_TRUE(s.holds) << s.failed_phase << ": " << s.reason;
  // The same pads held rigid (the default) do not yield.
  const auto r = GraspSimulator(soft, obj).simulate(top_down(Vec3::Zero()), soft.preshape("open"));
  ASSERT_TRUE(r.holds) << r.failed_phase << ": " << r.reason;
  EXPECT_LT(std::abs(touch - r.closed_q[0]), 1e-4);
  EXPECT_GT(touch - s.closed_q[0], 0.5 * soft.pad_compliance);
  EXPECT_LT(touch - s.closed_q[0], soft.pad_compliance + 1e-4);
  const auto f =
      GraspSimulator(franka(), obj, {}, compliant).simulate(top_down(Vec3::Zero()), franka().preshape("open"));
  ASSERT_TRUE(f.holds) << f.failed_phase << ": " << f.reason;
  EXPECT_LT(std::abs(touch - f.closed_q[0]), 1e-4);
}

TEST(GraspSim, PartsStandStillOnTheirMostStableFaceAndToppleAsGiven) {
  // geometry::stable_placements against physics: the CGAL rotor and spool, scaled to 60 mm,
  // on a bed with their lowest point on it. As their meshes are oriented they topple; turned
  // onto the most stable face they stand still.
  const std::filesystem::path dir = std::filesystem::path(PICKPLAN_SHARED_DATA) / "objects/cgal";
  if (!std::filesystem::exists(dir)) {
    if (std::getenv("CI")) FAIL() << dir << " is missing";
    GTEST_SKIP() << dir << " not present";
  }
  Fixture bed;
  bed.name = "bed";
  bed.size = Vec3(0.235, 0.235, 0.01);
  bed.pose.translation() = Vec3(0, 0, -0.005);  // top face at z = 0
  bed.support = true;
  for (const char* name : {"rotor", "spool"}) {
    geometry::MeshLoadSettings ls;
    ls.unit = geometry::LengthUnit::kMetre;
    auto mesh = geometry::load_mesh(dir / (std::string(name) + ".off"), ls).mesh;
    mesh = mesh.scaled(0.06 / mesh.bounds().extent().maxCoeff());
    SimObject obj;
    obj.name = name;
    obj.mesh = mesh;
    obj.mass = 0.02;
    GraspSimulator sim(franka(), obj, {bed});
    auto on_bed = [&](const Eigen::Matrix3d& R) {
      Pose p = Pose::Identity();
      p.linear() = R;
      double low = 1e9;
      for (const auto& v : mesh.vertices()) low = std::min(low, (R * v).z());
      p.translation().z() = -low;
      return p;
    };
    const auto placements =
        geometry::stable_placements(mesh, geometry::compute_mass_properties(mesh).center_of_mass);
    ASSERT_FALSE(placements.empty()) << name;
    EXPECT_LT(sim.rest_drift(1.0, on_bed(placements[0].rotation)), 1e-3) << name << " on its face";
    EXPECT_GT(sim.rest_drift(1.0, on_bed(Eigen::Matrix3d::Identity())), 2e-3) << name << " as given";
  }
}

TEST(GraspSim, PartsRestOnTheBedOnTheirConvexDecomposition) {
  // The object collides as its decomposition (within 5 % of its volume): each part, on its
  // most stable face on the bed, stays put instead of sinking in or falling through. A sample
  // of the parts unless PICKPLAN_DECOMP_ALL=1.
  const std::filesystem::path dir = std::filesystem::path(PICKPLAN_SHARED_DATA) / "objects/cgal";
  const bool shared = std::filesystem::exists(dir);
  if (!shared && std::getenv("CI")) FAIL() << dir << " is missing";
  std::vector<std::pair<std::filesystem::path, geometry::LengthUnit>> parts = {
      {std::filesystem::path(PICKPLAN_SOURCE_DIR) / "data/objects/bracket.stl",
       geometry::LengthUnit::kMillimetre}};
  const bool all = std::getenv("PICKPLAN_DECOMP_ALL") != nullptr;
  for (const char* name : {"couplingdown", "pinion", "joint", "anchor"}) {
    if (shared && (all || std::string(name) != "anchor")) {
      parts.push_back({dir / (std::string(name) + ".off"), geometry::LengthUnit::kMetre});
    }
  }
  Fixture bed;
  bed.name = "bed";
  bed.size = Vec3(0.235, 0.235, 0.01);
  bed.pose.translation() = Vec3(0, 0, -0.005);  // top face at z = 0
  bed.support = true;
  for (const auto& [file, unit] : parts) {
    geometry::MeshLoadSettings ls;
    ls.unit = unit;
    auto mesh = geometry::load_mesh(file, ls).mesh;
    if (unit == geometry::LengthUnit::kMetre) {
      mesh = mesh.scaled(0.06 / mesh.bounds().extent().maxCoeff());
    }
    SimObject obj;
    obj.name = file.stem().string();
    obj.mesh = mesh;
    obj.mass = 0.02;
    obj.decomposition.budget_s = 0;
    GraspSimulator sim(franka(), obj, {bed});
    EXPECT_LE(sim.decomposition().volume_error, 0.05) << obj.name;
    EXPECT_GE(sim.decomposition().pieces.size(), 2u) << obj.name;
    const auto placements =
        geometry::stable_placements(mesh, geometry::compute_mass_properties(mesh).center_of_mass);
    ASSERT_FALSE(placements.empty()) << obj.name;
    Pose p = Pose::Identity();
    p.linear() = placements[0].rotation;
    double low = 1e9;
    for (const auto& v : mesh.vertices()) low = std::min(low, (p.linear() * v).z());
    p.translation().z() = -low;
    EXPECT_LT(sim.rest_drift(1.0, p), 1e-3) << obj.name;
  }
  if (!shared) GTEST_SKIP() << dir << " not present: the bracket only";
}

TEST(GraspSim, ObjectRestingOnAFixtureDoesNotDrift) {
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.03), 0.3);
  Fixture bed;
  bed.name = "bed";
  bed.size = Vec3(0.235, 0.235, 0.01);
  bed.pose.translation() = Vec3(0, 0, -0.015 - 0.005);  // top face at the box's bottom
  bed.support = true;
  GraspSimulator sim(franka(), obj, {bed});
  EXPECT_LT(sim.rest_drift(2.0), 1e-3);
}

TEST(GraspSim, SameInputsGiveTheSameVerdictAndNumbers) {
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3);
  GraspSimulator a(franka(), obj);
  GraspSimulator b(franka(), obj);
  const Pose tcp = top_down(Vec3(0.01, 0, 0.01));
  const auto r1 = a.simulate(tcp, franka().preshape("open"));
  const auto r2 = a.simulate(tcp, franka().preshape("open"));
  const auto r3 = b.simulate(tcp, franka().preshape("open"));
  for (const auto* r : {&r2, &r3}) {
    EXPECT_EQ(r1.holds, r->holds);
    EXPECT_EQ(r1.steps, r->steps);
    EXPECT_EQ(r1.max_translation, r->max_translation);
    EXPECT_EQ(r1.max_rotation, r->max_rotation);
    EXPECT_EQ(r1.closed_q, r->closed_q);
  }
  EXPECT_EQ(a.mjcf(), b.mjcf());
}

TEST(GraspSim, ReturnsWithinItsBudget) {
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3);
  SimSettings s;
  s.budget_s = 0.02;
  GraspSimulator sim(franka(), obj, {}, s);
  Stopwatch clock;
  const auto r = sim.simulate(top_down(Vec3(0, 0, 0.005)), franka().preshape("open"));
  EXPECT_LT(clock.seconds(), 0.02 + 0.05);
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.holds);
}

TEST(GraspSim, RefusesBadInput) {
  const auto obj = testing::box_object(Vec3(0.05, 0.04, 0.05), 0.3);
  GraspSimulator sim(franka(), obj);
  const std::vector<double> wrong(3, 0.0);
  EXPECT_THROW(sim.simulate(top_down(Vec3::Zero()), wrong), InputError);
  SimObject open;
  open.mesh = geometry::TriangleMesh({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, {{0, 1, 2}});
  EXPECT_THROW(GraspSimulator(franka(), open), InputError);
  SimSettings bad;
  bad.timestep = 0;
  EXPECT_THROW(GraspSimulator(franka(), obj, {}, bad), InputError);
}

}  // namespace
}  // namespace pickplan::sim
