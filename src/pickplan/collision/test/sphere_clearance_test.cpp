// The sphere checker's clearance (signed gaps) against known answers and a brute-force
// reference in double, and certified motions (free bubbles) against a thin obstacle that
// sampled checks miss.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "mbm_data.hpp"
#include "pickplan/collision/fcl_checker.hpp"
#include "pickplan/collision/sphere_checker.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/core/error.hpp"
#include "robot_data.hpp"

#include "allocation_counter.hpp"

namespace pickplan::collision {
namespace {

constexpr double kM = SphereChecker::kFloatMargin;

Pose at(double x, double y, double z) {
  Pose p = Pose::Identity();
  p.translation() = Vec3(x, y, z);
  return p;
}

// One sphere of radius r at the end of a 1 m arm turning about z.
struct Arm {
  robot::RobotModel model;
  SphereModel spheres;
  explicit Arm(double r) {
    model = robot::parse_urdf(R"(<robot name="r">
      <link name="base"/>
      <link name="arm"><collision><origin xyz="1 0 0"/><geometry><sphere radius=")" +
                                  std::to_string(r) + R"("/></geometry></collision></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    </robot>)",
                              "r.urdf", ".");
    spheres.link_spheres.resize(model.links.size());
    spheres.link_spheres[model.find_link("arm")].push_back({Vec3(1, 0, 0), r});
  }
};

std::vector<SphereCheckerSettings> every_kernel() {
  std::vector<SphereCheckerSettings> out;
  for (int isa : {0, 1, 2}) {  // generic, AVX2, AVX-512 (where the CPU has them)
    SphereCheckerSettings st;
    st.use_avx2 = isa > 0;
    st.use_avx512 = isa > 1;
    out.push_back(st);
  }
  return out;
}

TEST(SphereClearance, KnownAnswersAgainstEveryPrimitive) {
  const Arm arm(0.1);
  struct Case {
    Shape shape;
    double angle, gap;  // the sphere (centre at angle on the unit circle) and its gap
  };
  const double d0 = std::hypot(0.9, 1.08) - 0.1;  // from (1, 0, 0) to the box's corner edge
  const std::vector<Case> cases = {
      {Shape::box(Vec3(0.2, 0.2, 0.2), at(0, 1.18, 0)), std::numbers::pi / 2, -0.02},
      {Shape::box(Vec3(0.2, 0.2, 0.2), at(0, 1.18, 0)), 0.0, d0},
      {Shape::box(Vec3(1, 1, 1), at(0, 1, 0)), std::numbers::pi / 2, -0.6},  // centre inside
      {Shape::sphere(0.05, at(0, 0.7, 0)), std::numbers::pi / 2, 0.15},
      {Shape::cylinder(0.05, 1.0, at(0, 1.3, 0.3)), std::numbers::pi / 2, 0.15},
      {Shape::cylinder(0.05, 0.2, at(0, 1, 0.4)), std::numbers::pi / 2, 0.2},  // over an end
      {Shape::capsule(0.05, 0.4, at(0, 1.3, 0)), std::numbers::pi / 2, 0.15},
      {Shape::capsule(0.05, 0.4, at(0, 1, 0.5)), std::numbers::pi / 2, 0.15},  // over an end
  };
  for (const auto& st : every_kernel())
    for (std::size_t i = 0; i < cases.size(); ++i) {
      Scene s;
      s.objects.push_back({"o", {cases[i].shape}});
      SphereChecker c(arm.model, arm.spheres, s, {}, st);
      const double g = c.clearance(std::vector<double>{cases[i].angle});
      EXPECT_NEAR(g, cases[i].gap - kM, 2e-6) << "case " << i << " kernel " << c.kernel();
    }
  // An obstacle the sphere can never reach (beyond the arm's reach) does not count.
  {
    Scene s;
    s.objects.push_back({"far", {Shape::sphere(0.05, at(0, 1.5, 0))}});
    SphereChecker c(arm.model, arm.spheres, s);
    EXPECT_EQ(c.clearance(std::vector<double>{std::numbers::pi / 2}),
              std::numeric_limits<double>::infinity());
  }
  // No obstacle, no self pair: nothing to be near.
  SphereChecker empty(arm.model, arm.spheres, Scene{});
  EXPECT_EQ(empty.clearance(std::vector<double>{0.0}), std::numeric_limits<double>::infinity());
  EXPECT_THROW(empty.clearance(std::vector<double>{0.0, 1.0}), InputError);
  EXPECT_THROW(empty.clearance(std::vector<double>{std::nan("")}), InputError);
}

TEST(SphereClearance, KnownAnswerOfASelfPair) {
  // A planar chain of three 1 m links, a sphere of radius 0.05 in the middle of each; links 1
  // and 3 are the only pair that is not adjacent.
  const auto m = robot::parse_urdf(R"(<robot name="r">
    <link name="base"/>
    <link name="l1"><collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
    <link name="l2"><collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
    <link name="l3"><collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
    <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
    <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
    <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  </robot>)",
                                   "r.urdf", ".");
  SphereModel sm;
  sm.link_spheres.resize(m.links.size());
  for (const char* l : {"l1", "l2", "l3"}) sm.link_spheres[m.find_link(l)].push_back({Vec3(0.5, 0, 0), 0.05});
  for (const auto& st : every_kernel()) {
    SphereChecker c(m, sm, Scene{}, {}, st);
    for (const auto& q : {std::vector<double>{0.3, 0, 0}, std::vector<double>{0.3, 2.5, 2.5},
                          std::vector<double>{-1, 2.9, 2.9}}) {
      const Vec3 p1(0.5 * std::cos(q[0]), 0.5 * std::sin(q[0]), 0);
      const double a2 = q[0] + q[1], a3 = a2 + q[2];
      const Vec3 o3(std::cos(q[0]) + std::cos(a2), std::sin(q[0]) + std::sin(a2), 0);
      const Vec3 p3 = o3 + 0.5 * Vec3(std::cos(a3), std::sin(a3), 0);
      EXPECT_NEAR(c.clearance(q), (p1 - p3).norm() - 0.1 - 2 * kM, 2e-6) << c.kernel();
    }
  }
}

// Signed distance (double) from p to a primitive shape.
double signed_distance(const Shape& s, const Vec3& p) {
  const Vec3 l = s.pose.inverse() * p;
  switch (s.kind) {
    case Shape::Kind::kSphere:
      return l.norm() - s.radius;
    case Shape::Kind::kBox: {
      const Vec3 e = l.cwiseAbs() - 0.5 * s.size;
      return e.cwiseMax(0.0).norm() + std::min(e.maxCoeff(), 0.0);
    }
    case Shape::Kind::kCylinder: {
      const double er = std::hypot(l.x(), l.y()) - s.radius, ez = std::abs(l.z()) - 0.5 * s.length;
      return std::hypot(std::max(er, 0.0), std::max(ez, 0.0)) + std::min(std::max(er, ez), 0.0);
    }
    case Shape::Kind::kCapsule: {
      const double ez = std::max(std::abs(l.z()) - 0.5 * s.length, 0.0);
      return std::sqrt(l.x() * l.x() + l.y() * l.y() + ez * ez) - s.radius;
    }
    case Shape::Kind::kMesh:
      break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// The obvious computation: every sphere of the model (double forward kinematics) against
// every obstacle (meshes as the checker's cover) and every sphere of every checked pair.
double brute_force_clearance(const robot::RobotModel& m, const SphereModel& sm,
                             const AllowedCollisionMatrix& acm, const Scene& scene,
                             std::span<const double> q) {
  robot::RobotData d(m);
  robot::forward_kinematics(m, d, q);
  std::vector<std::vector<Sphere>> world(m.links.size());
  for (std::size_t l = 0; l < m.links.size(); ++l)
    for (const Sphere& s : sm.link_spheres[l])
      world[l].push_back({d.link_poses[l] * s.center, s.radius + kM});
  std::vector<Shape> shapes;
  for (const auto& o : scene.objects)
    for (const Shape& s : o.shapes) {
      if (s.kind != Shape::Kind::kMesh) {
        shapes.push_back(s);
        continue;
      }
      for (const Sphere& c : cover_shape(s)) shapes.push_back(Shape::sphere(c.radius, at(c.center.x(), c.center.y(), c.center.z())));
    }
  double best = std::numeric_limits<double>::infinity();
  for (const auto& link : world)
    for (const Sphere& s : link)
      for (const Shape& o : shapes) best = std::min(best, signed_distance(o, s.center) - s.radius);
  AllowedCollisionMatrix skip = acm;
  for (const auto& [a, b] : adjacent_link_pairs(m)) skip.allow(a, b);
  for (std::size_t a = 0; a < world.size(); ++a)
    for (std::size_t b = a + 1; b < world.size(); ++b) {
      if (world[a].empty() || world[b].empty() || skip.allowed(static_cast<int>(a), static_cast<int>(b)))
        continue;
      for (const Sphere& s : world[a])
        for (const Sphere& u : world[b])
          best = std::min(best, (s.center - u.center).norm() - s.radius - u.radius);
    }
  return best;
}

TEST(SphereClearance, MatchesBruteForceOnRandomPandaConfigurations) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto model = robot::load_urdf(testing::panda_dir() / "panda.urdf");
  const auto acm = testing::panda_acm(model);
  const auto links = make_robot_bodies(model, acm);
  const SphereModel sm = generate_sphere_model(model, links, {}, /*pair_tables=*/false);
  // MBM scenes of each kind, and one with every primitive kind near the arm.
  std::vector<Scene> scenes;
  const auto& mbm = testing::MbmData::problems("panda");
  for (std::size_t i = 0; i < mbm.size(); i += 100) scenes.push_back(load_planning_scene(mbm[i].scene));
  Scene mixed;
  mixed.objects.push_back({"box", {Shape::box(Vec3(0.3, 0.2, 0.1), at(0.4, 0.2, 0.4))}});
  mixed.objects.push_back({"cyl", {Shape::cylinder(0.05, 0.3, at(0.3, -0.3, 0.5))}});
  mixed.objects.push_back({"cap", {Shape::capsule(0.04, 0.2, at(-0.3, 0.3, 0.6))}});
  mixed.objects.push_back({"ball", {Shape::sphere(0.08, at(0.0, 0.5, 0.8))}});
  scenes.push_back(mixed);
  ASSERT_GE(scenes.size(), 2u);
  Rng rng(5);
  int negative = 0, positive = 0;
  double worst = 0;
  for (const auto& st : every_kernel())
    for (const Scene& scene : scenes) {
      SphereChecker c(model, sm, scene, acm, st);
      for (int t = 0; t < 40; ++t) {
        const auto q = robot::random_configuration(model, rng);
        const double fast = c.clearance(q), ref = brute_force_clearance(model, sm, acm, scene, q);
        ASSERT_NEAR(fast, ref, 2e-5) << "kernel " << c.kernel() << " sample " << t;
        worst = std::max(worst, std::abs(fast - ref));
        (ref < 0 ? negative : positive) += 1;
        // The checker calls a configuration colliding only where fine spheres overlap (no
        // pair tables here).
        if (c.in_collision(q)) {
          EXPECT_LT(ref, 1e-4) << "sample " << t;
        }
      }
    }
  std::printf("clearance vs brute force: worst difference %.3g m; %d overlapping, %d apart\n",
              worst, negative, positive);
  EXPECT_GT(negative, 0);
  EXPECT_GT(positive, 0);
}

TEST(CertifiedEdge, ThinObstacleBetweenSamplesIsRejected) {
  // A sphere of radius 1 cm on a 1 m arm turns from 0 to 1 rad; a plate 1 mm thick stands
  // radially at 10.5 / 32 rad, half-way between two of the states a 1/32 rad check samples
  // (each 15.6 mm from it): the sampled check calls the motion free, though the arm passes
  // through the plate.
  const Arm arm(0.01);
  const double plate = 10.5 / 32;
  Scene s;
  s.objects.push_back({"plate", {Shape::box(Vec3(0.3, 0.001, 0.1),
                                            Pose(Eigen::AngleAxisd(plate, Vec3::UnitZ())) * at(1, 0, 0))}});
  const std::vector<double> a{0.0}, b{1.0};
  for (const auto& st : every_kernel()) {
    SphereChecker c(arm.model, arm.spheres, s, {}, st);
    FclChecker exact(arm.model, s);
    for (int k = 0; k <= 32; ++k) {
      const std::vector<double> q{k / 32.0};
      ASSERT_FALSE(c.in_collision(q)) << k;
      ASSERT_FALSE(exact.in_collision(q)) << k;
    }
    ASSERT_TRUE(c.in_collision(std::vector<double>{plate}));
    EXPECT_FALSE(c.motion_in_collision(a, b, 1.0 / 32, nullptr,
                                       CollisionChecker::StepNorm::kEuclidean));
    const CertifyResult r = c.certify_motion(a, b);
    EXPECT_TRUE(r.supported);
    EXPECT_FALSE(r.certified) << c.kernel();
    // The same motion short of the plate is certified, and so is the whole one once the
    // plate stands beyond it.
    const CertifyResult before = c.certify_motion(a, std::vector<double>{0.25});
    EXPECT_TRUE(before.certified) << c.kernel();
    EXPECT_GE(before.states, 2);
    Scene away;
    away.objects.push_back({"plate", {Shape::box(Vec3(0.3, 0.001, 0.1),
                                                 Pose(Eigen::AngleAxisd(1.2, Vec3::UnitZ())) * at(1, 0, 0))}});
    c.set_scene(away);
    EXPECT_TRUE(c.certify_motion(a, b).certified) << c.kernel();
    // Backwards through the plate: rejected too.
    c.set_scene(s);
    EXPECT_FALSE(c.certify_motion(b, a).certified);
  }
  // The exact checker certifies from FCL's distances: the same verdicts.
  FclChecker exact(arm.model, s);
  EXPECT_TRUE(exact.certifies_motions());
  EXPECT_FALSE(exact.certify_motion(a, b).certified);
  EXPECT_TRUE(exact.certify_motion(a, std::vector<double>{0.25}).certified);
}

TEST(CertifiedEdge, NoHeapAllocationOnceWarmAndCertifiedMotionsAreFree) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto model = robot::load_urdf(testing::panda_dir() / "panda.urdf");
  const auto acm = testing::panda_acm(model);
  const auto links = make_robot_bodies(model, acm);
  const SphereModel sm = generate_sphere_model(model, links, {}, /*pair_tables=*/false);
  const auto& problems = testing::MbmData::problems("panda");
  ASSERT_FALSE(problems.empty());
  const Scene scene = load_planning_scene(problems[350].scene);
  SphereChecker c(model, sm, scene, acm);
  FclChecker exact(model, links, scene);
  // Short motions from free random states in random directions.
  Rng rng(3);
  std::vector<std::pair<std::vector<double>, std::vector<double>>> motions;
  while (motions.size() < 60) {
    const auto a = robot::random_configuration(model, rng);
    if (c.in_collision(a)) continue;
    auto b = a;
    for (double& v : b) v += rng.uniform(-0.3, 0.3);
    motions.emplace_back(a, b);
  }
  std::vector<char> verdicts;
  for (const auto& [a, b] : motions) {
    verdicts.push_back(c.certify_motion(a, b).certified);
    c.clearance(a);
  }
  const long before = g_allocations.load();
  int certified = 0, states = 0;
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const CertifyResult r = c.certify_motion(motions[i].first, motions[i].second);
    EXPECT_EQ(r.certified, verdicts[i] != 0);  // the same verdict again
    certified += r.certified;
    states += r.states;
    c.clearance(motions[i].first);
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << "heap allocations in certify_motion / clearance";
  std::printf("%d of %zu motions certified, %d clearances\n", certified, motions.size(), states);
  EXPECT_GT(certified, 10);
  EXPECT_LT(certified, static_cast<int>(motions.size()));
  // Every certified motion is free for FCL at 1/1024 rad.
  for (std::size_t i = 0; i < motions.size(); ++i)
    if (verdicts[i]) {
      EXPECT_FALSE(exact.motion_in_collision(motions[i].first, motions[i].second, 1.0 / 1024,
                                             nullptr, CollisionChecker::StepNorm::kEuclidean))
          << "motion " << i;
    }
}

}  // namespace
}  // namespace pickplan::collision
