#include "pickplan/grasp/robust.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "pickplan/geometry/primitives.hpp"

namespace pickplan::grasp {
namespace {

// Approach from above (TCP z = −z of the object), fingers closing along ±y.
hand::Pose top_down(const geometry::Vec3& at) {
  hand::Pose p = hand::Pose::Identity();
  p.linear() = Eigen::AngleAxisd(M_PI, geometry::Vec3::UnitX()).toRotationMatrix();
  p.translation() = at;
  return p;
}

struct Scene {
  explicit Scene(geometry::TriangleMesh m)
      : mesh(std::move(m)), bvh(mesh), info(object_frame_info(mesh)) {}
  geometry::TriangleMesh mesh;
  geometry::MeshBvh bvh;
  ObjectFrameInfo info;
};

const hand::HandModel& franka() {
  static const hand::HandModel h = hand::load_hand(hand::shipped_hands().at("franka_hand"));
  return h;
}
const Scene& box() {  // 40 × 40 × 60 mm: the 80 mm jaw closes on the ±y faces
  static const Scene s(geometry::make_box(geometry::Vec3(0.04, 0.04, 0.06), 2));
  return s;
}
const Scene& sphere() {  // r = 30 mm
  static const Scene s(geometry::make_icosphere(0.03, 4));
  return s;
}

RobustResult robust(const Scene& sc, const hand::Pose& T, const RobustSettings& s,
                    const GraspEvalSettings& es = {}) {
  return robust_epsilon(franka(), sc.mesh, sc.bvh, sc.info, T, es, s);
}

double rotation_angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

TEST(RobustSample, ZeroErrorsLeavePoseAndFrictionBitIdentical) {
  RobustSettings s;
  s.position_sigma = s.rotation_sigma = s.friction_sigma = 0;
  hand::Pose T = top_down({0.011, -0.007, 0.023});
  T.linear() = T.linear() * Eigen::AngleAxisd(0.3, geometry::Vec3(1, 2, 3).normalized());
  ObjectFrameInfo info;
  info.center_of_mass = geometry::Vec3(0.003, 0.1, -0.02);
  for (int i = 0; i < 20; ++i) {
    const RobustSample r = robust_sample(T, info, 0.45, 0.004, s, i);
    EXPECT_TRUE(r.tcp_in_object.matrix() == T.matrix()) << i;
    EXPECT_EQ(r.friction, 0.45);
    EXPECT_EQ(r.torsional_friction, 0.004);
  }
}

TEST(RobustSample, HandErrorTurnsAboutTheTcpObjectErrorAboutTheCentreOfMass) {
  const hand::Pose T = top_down({0.01, 0.02, 0.03});
  ObjectFrameInfo info;
  info.center_of_mass = geometry::Vec3(-0.01, 0.005, 0.0);
  const int n = 4000;
  // Hand rotation only: the TCP origin stays, the angle has E[θ²] = σ².
  RobustSettings s;
  s.position_sigma = 0;
  s.perturb_object = false;
  s.perturb_friction = false;
  double sum_sq = 0;
  for (int i = 0; i < n; ++i) {
    const auto r = robust_sample(T, info, 0.5, 0, s, i);
    EXPECT_LT((r.tcp_in_object.translation() - T.translation()).norm(), 1e-15);
    const double a = rotation_angle(T.linear().transpose() * r.tcp_in_object.linear());
    sum_sq += a * a;
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n) / s.rotation_sigma, 1.0, 0.05);
  // Object rotation only: the TCP keeps its distance from the centre of mass and its pose
  // relative to it, seen from the TCP frame, does not change (a rigid turn about c).
  s = RobustSettings{};
  s.position_sigma = 0;
  s.perturb_hand = false;
  const geometry::Vec3 d0 = T.translation() - info.center_of_mass;
  for (int i = 0; i < 200; ++i) {
    const auto r = robust_sample(T, info, 0.5, 0, s, i);
    const geometry::Vec3 d = r.tcp_in_object.translation() - info.center_of_mass;
    EXPECT_NEAR(d.norm(), d0.norm(), 1e-15);
    EXPECT_LT((r.tcp_in_object.linear().transpose() * d - T.linear().transpose() * d0).norm(),
              1e-15);
    EXPECT_GT(rotation_angle(T.linear().transpose() * r.tcp_in_object.linear()), 0);
  }
  // Translation only: per axis mean 0 and σ; hand and object errors add (variance 2σ²).
  for (const bool object : {false, true}) {
    s = RobustSettings{};
    s.rotation_sigma = 0;
    s.perturb_object = object;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      const geometry::Vec3 e =
          robust_sample(T, info, 0.5, 0, s, i).tcp_in_object.translation() - T.translation();
      sum += e;
      sq += e.cwiseProduct(e);
    }
    const double expected = s.position_sigma * (object ? std::sqrt(2.0) : 1.0);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(std::abs(sum[k] / n), 4 * expected / std::sqrt(n)) << k;
      EXPECT_NEAR(std::sqrt(sq[k] / n) / expected, 1.0, 0.05) << k;
    }
  }
}

TEST(RobustSample, FrictionIsClampedAtZeroAndScalesTorsion) {
  RobustSettings s;
  s.friction_sigma = 0.1;
  const double mu = 0.05, gamma = 0.004;
  const int n = 4000;
  int clamped = 0;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const auto r = robust_sample(top_down({0, 0, 0}), {}, mu, gamma, s, i);
    ASSERT_GE(r.friction, 0);
    clamped += r.friction == 0;
    sum += r.friction;
    EXPECT_NEAR(r.torsional_friction, gamma * r.friction / mu, 1e-15);
  }
  // P(μ + N(0, 0.1²) < 0) = Φ(−0.5) = 0.3085; E[max(0, X)] = μΦ(μ/σ) + σφ(μ/σ) = 0.0698.
  EXPECT_NEAR(static_cast<double>(clamped) / n, 0.3085, 0.025);
  EXPECT_NEAR(sum / n, 0.0698, 0.004);
}

TEST(RobustEpsilon, SameSeedSameResultForAnyThreadCount) {
  RobustSettings s;
  s.samples = 40;
  s.seed = 1234;
  s.keep_samples = true;
  const auto a = robust(sphere(), top_down({0, 0, 0.01}), s);
  EXPECT_EQ(a.seed, 1234u);
  EXPECT_EQ(a.samples, 40);
  EXPECT_EQ(a.status, Status::kOk);
  EXPECT_GT(a.fc_fraction, 0);
  EXPECT_LT(a.fc_fraction, 1);  // the figures below mix valid and invalid samples
  for (const int threads : {1, 2, 3, 7}) {
    s.threads = threads;
    const auto b = robust(sphere(), top_down({0, 0, 0.01}), s);
    EXPECT_EQ(a.mean_epsilon, b.mean_epsilon) << threads;
    EXPECT_EQ(a.std_epsilon, b.std_epsilon) << threads;
    EXPECT_EQ(a.min_epsilon, b.min_epsilon) << threads;
    EXPECT_EQ(a.max_epsilon, b.max_epsilon) << threads;
    EXPECT_EQ(a.force_closure_samples, b.force_closure_samples) << threads;
    EXPECT_EQ(a.collision_samples, b.collision_samples) << threads;
    EXPECT_EQ(a.sample_epsilon, b.sample_epsilon) << threads;
  }
  // A reused workspace changes nothing; another seed changes the samples.
  RobustWorkspace ws;
  s.threads = 2;
  for (int k = 0; k < 2; ++k) {
    const auto c = robust_epsilon(franka(), sphere().mesh, sphere().bvh, sphere().info,
                                  top_down({0, 0, 0.01}), {}, s, ws);
    EXPECT_EQ(a.sample_epsilon, c.sample_epsilon);
  }
  s.seed = 1235;
  const auto d = robust(sphere(), top_down({0, 0, 0.01}), s);
  EXPECT_EQ(d.seed, 1235u);
  EXPECT_NE(a.sample_epsilon, d.sample_epsilon);
  // The statistics are those of the per-sample values.
  double sum = 0, sq = 0, lo = 1e9, hi = 0;
  int valid = 0;
  for (const double e : a.sample_epsilon) {
    sum += e;
    lo = std::min(lo, e);
    hi = std::max(hi, e);
    valid += e > 0;
  }
  const double mean = sum / a.samples;
  for (const double e : a.sample_epsilon) sq += (e - mean) * (e - mean);
  EXPECT_DOUBLE_EQ(a.mean_epsilon, mean);
  EXPECT_DOUBLE_EQ(a.std_epsilon, std::sqrt(sq / a.samples));
  EXPECT_EQ(a.min_epsilon, lo);
  EXPECT_EQ(a.max_epsilon, hi);
  EXPECT_EQ(a.force_closure_samples, valid);
  EXPECT_DOUBLE_EQ(a.fc_fraction, valid / 40.0);
}

TEST(RobustEpsilon, OneUnperturbedSampleIsThePlainEpsilon) {
  RobustSettings s;
  s.samples = 1;
  s.position_sigma = s.rotation_sigma = s.friction_sigma = 0;
  quality::QualityWorkspace qws;
  for (const Scene* sc : {&box(), &sphere()}) {
    const hand::Pose T = top_down({0.002, 0, 0.004});
    const auto plain = evaluate_grasp(franka(), sc->mesh, sc->bvh, sc->info, T, {}, qws);
    ASSERT_TRUE(plain.valid);
    const auto r = robust(*sc, T, s);
    EXPECT_EQ(r.mean_epsilon, plain.quality.epsilon);
    EXPECT_EQ(r.min_epsilon, plain.quality.epsilon);
    EXPECT_EQ(r.max_epsilon, plain.quality.epsilon);
    EXPECT_EQ(r.std_epsilon, 0);
    EXPECT_EQ(r.fc_fraction, 1);
    // Several unperturbed samples: each is the plain ε, bit for bit.
    RobustSettings s5 = s;
    s5.samples = 5;
    s5.keep_samples = true;
    for (const double e : robust(*sc, T, s5).sample_epsilon) EXPECT_EQ(e, plain.quality.epsilon);
  }
}

TEST(RobustEpsilon, NonForceClosureGraspsScoreZero) {
  // Frictionless pads cannot hold the box against a sideways push: never force closure.
  GraspEvalSettings frictionless;
  frictionless.friction = 0.0;
  quality::QualityWorkspace qws;
  const auto plain = evaluate_grasp(franka(), box().mesh, box().bvh, box().info,
                                    top_down({0, 0, 0}), frictionless, qws);
  ASSERT_GE(plain.contacts.size(), 2u);
  ASSERT_FALSE(plain.quality.force_closure);
  RobustSettings s;
  s.friction_sigma = 0;
  s.samples = 30;
  auto r = robust(box(), top_down({0, 0, 0}), s, frictionless);
  EXPECT_EQ(r.mean_epsilon, 0);
  EXPECT_EQ(r.max_epsilon, 0);
  EXPECT_EQ(r.fc_fraction, 0);
  EXPECT_EQ(r.samples, 30);
  // A hand 20 cm above the box touches nothing.
  r = robust(box(), top_down({0, 0, 0.2}), RobustSettings{});
  EXPECT_EQ(r.mean_epsilon, 0);
  EXPECT_EQ(r.force_closure_samples, 0);
  EXPECT_EQ(r.samples, 25);
}

// With rigid pads, any tilt of the hand turns a flat pad-on-face patch into a corner or edge
// touch (the closing simulation does not let the box turn into the jaws), so the box tests
// perturb positions only; the sphere test below uses the full default model.
TEST(RobustEpsilon, BoxCentreGraspIsMoreRobustThanOneNearTheTopEdge) {
  RobustSettings s;
  s.rotation_sigma = 0;
  s.samples = 200;
  s.seed = 7;
  // Centre: the pads cover the faces from z = −9 mm to the top. Edge: the fingertips reach
  // only 4 mm below the top edge (TCP 5 mm above the top face).
  const auto centre = robust(box(), top_down({0, 0, 0}), s);
  const auto edge = robust(box(), top_down({0, 0, 0.035}), s);
  const auto q0 = robust(
      box(), top_down({0, 0, 0.035}),
      RobustSettings{.position_sigma = 0, .rotation_sigma = 0, .friction_sigma = 0, .samples = 1});
  ASSERT_EQ(q0.fc_fraction, 1);  // the edge grasp itself holds
  EXPECT_GT(centre.fc_fraction, edge.fc_fraction + 0.1);
  EXPECT_GT(centre.fc_fraction, 0.9);
  EXPECT_GT(centre.mean_epsilon, edge.mean_epsilon);
}

TEST(RobustEpsilon, SphereEquatorGraspIsMoreRobustThanOneNearThePole) {
  RobustSettings s;  // the default model: 5 mm / 0.05 rad on hand and object, σ_μ = 0.1
  s.samples = 200;
  s.seed = 11;
  const auto equator = robust(sphere(), top_down({0, 0, 0}), s);
  const auto high = robust(sphere(), top_down({0, 0, 0.02}), s);
  EXPECT_GT(equator.fc_fraction, high.fc_fraction + 0.1);
  EXPECT_GT(equator.mean_epsilon, high.mean_epsilon);
}

TEST(RobustEpsilon, LargerErrorsDoNotRaiseTheEdgeGraspsForceClosureFraction) {
  // The same seed scales the same draws (common random numbers), so each sample's relative
  // error grows with σ; the edge grasp's force-closure region is star-shaped around it.
  RobustSettings s;
  s.rotation_sigma = 0;
  s.samples = 200;
  s.seed = 3;
  double last = 1.0;
  for (const double sigma : {0.001, 0.002, 0.005, 0.01, 0.02}) {
    s.position_sigma = sigma;
    const auto r = robust(box(), top_down({0, 0, 0.035}), s);
    EXPECT_LE(r.fc_fraction, last) << sigma;
    last = r.fc_fraction;
  }
  EXPECT_LT(last, 0.5);
  // With tilts on as well, rigid pads on the box mostly touch along edges or at corners: the
  // fraction stays low at every σ (tilted line contacts can hold a few samples, so it is not
  // strictly monotone there).
  double first = -1;
  for (const double sigma : {0.001, 0.002, 0.005, 0.01, 0.02}) {
    s.position_sigma = sigma;
    s.rotation_sigma = 10 * sigma;
    const auto r = robust(box(), top_down({0, 0, 0.035}), s);
    if (first < 0) first = r.fc_fraction;
    EXPECT_LE(r.fc_fraction, std::max(first, 0.0) + 0.05) << sigma;
  }
}

TEST(RobustEpsilon, BadSettingsAreInputErrors) {
  const hand::Pose T = top_down({0, 0, 0});
  auto expect_error = [&](RobustSettings s, const char* what) {
    try {
      robust(box(), T, s);
      ADD_FAILURE() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error({.samples = 0}, "samples");
  expect_error({.position_sigma = -0.001}, "position_sigma");
  expect_error({.rotation_sigma = std::nan("")}, "rotation_sigma");
  expect_error({.friction_sigma = INFINITY}, "friction_sigma");
  expect_error({.threads = 0}, "threads");
  expect_error({.time_budget_s = std::nan("")}, "time_budget_s");
  // Errors inside worker threads reach the caller.
  GraspEvalSettings es;
  es.closing.preshape = "fist";
  EXPECT_THROW(robust(box(), T, {.threads = 3}, es), InputError);
  es = GraspEvalSettings{};
  es.friction = -0.1;
  EXPECT_THROW(robust(box(), T, {}, es), InputError);
  hand::Pose bad = T;
  bad.translation().x() = std::nan("");
  EXPECT_THROW(robust(box(), bad, {}), InputError);
}

TEST(RobustEpsilon, BudgetStopsEarlyWithAPrefixOfTheSamples) {
  RobustSettings s;
  s.samples = 1000;
  s.time_budget_s = 1e-4;
  s.keep_samples = true;
  const auto r = robust(sphere(), top_down({0, 0, 0}), s);
  EXPECT_EQ(r.status, Status::kTimeout);
  EXPECT_LT(r.samples, 1000);
  EXPECT_EQ(r.requested_samples, 1000);
  EXPECT_LT(r.time_s, 0.5);
  s.samples = std::max(1, r.samples);
  s.time_budget_s = INFINITY;
  const auto full = robust(sphere(), top_down({0, 0, 0}), s);
  EXPECT_EQ(full.status, Status::kOk);
  for (int i = 0; i < r.samples; ++i) EXPECT_EQ(r.sample_epsilon[i], full.sample_epsilon[i]);
}

TEST(RobustEpsilon, StoredInTheGraspRecord) {
  GraspQuality q;
  EXPECT_TRUE(std::isnan(q.robust_epsilon));
  const auto r = robust(sphere(), top_down({0, 0, 0}), {});
  store_robust(r, q);
  EXPECT_EQ(q.robust_epsilon, r.mean_epsilon);
  EXPECT_EQ(q.robust_samples, 25);
}

TEST(RobustEpsilon, CompliantPadsSurviveTheTiltsThatRigidPadsDoNot) {
  // The soft gripper's pads conform 3 mm (pad_compliance), so a tilted pad still touches the
  // box face in a patch; the rigid Franka pads touch at a corner. Full default error model;
  // exact contacts (hand::ClosingSettings' 1 µm patch tolerance, not the scoring's 0.5 mm
  // pad give), so only the compliance makes patches.
  const auto soft = hand::load_hand(hand::shipped_hands().at("soft_gripper"));
  RobustSettings s;
  s.samples = 100;
  s.seed = 7;
  GraspEvalSettings exact;
  exact.closing = hand::ClosingSettings{};
  const hand::Pose T = top_down({0, 0, 0.035});
  const auto compliant = robust_epsilon(soft, box().mesh, box().bvh, box().info, T, exact, s);
  const auto rigid = robust(box(), T, s, exact);
  EXPECT_GT(compliant.fc_fraction, 0.9);
  EXPECT_GT(compliant.fc_fraction, rigid.fc_fraction + 0.5);
}

TEST(RobustEpsilon, ArticulatedHandWithApproachIsRobustAndThreadInvariant) {
  // Barrett power grasp of a 60 mm cylinder lying along x, approaching from 25 cm above: each
  // sample approaches from its own perturbed start pose.
  hand::Pose lay = hand::Pose::Identity();
  lay.linear() = Eigen::AngleAxisd(M_PI / 2, geometry::Vec3::UnitY()).toRotationMatrix();
  const Scene cyl(geometry::make_cylinder(0.03, 0.3, 64).transformed(lay.linear(), {0, 0, 0}));
  const auto h = hand::load_hand(hand::shipped_hands().at("barrett_bh8"));
  GraspEvalSettings es;
  es.approach = true;
  es.closing.preshape = "power_cylindrical";
  RobustSettings s;
  s.seed = 1;
  s.keep_samples = true;
  const auto a = robust_epsilon(h, cyl.mesh, cyl.bvh, cyl.info, top_down({0, 0, 0.25}), es, s);
  EXPECT_GT(a.fc_fraction, 0.8);
  EXPECT_GT(a.mean_epsilon, 0);
  s.threads = 2;
  const auto b = robust_epsilon(h, cyl.mesh, cyl.bvh, cyl.info, top_down({0, 0, 0.25}), es, s);
  EXPECT_EQ(a.sample_epsilon, b.sample_epsilon);
  EXPECT_EQ(a.mean_epsilon, b.mean_epsilon);
}

}  // namespace
}  // namespace pickplan::grasp
