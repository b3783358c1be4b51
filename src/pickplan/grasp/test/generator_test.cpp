// Candidate generators: shared conformance tests over every registered generator, the medial
// balls of analytic shapes against their known medial axes, handle grasps on a mug, bad input.
#include "pickplan/grasp/generator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/grasp/generator_settings.hpp"
#include "pickplan/grasp/medial.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "bounded_settings.hpp"

namespace pickplan::grasp {
namespace {

const hand::HandModel& franka() {
  static const hand::HandModel h = hand::load_hand_by_name("franka_hand");
  return h;
}

// The conformance object: a ball 5 cm across. Doubly curved, so every pad touches it in one
// point (on ruled surfaces such as a cylinder's side the parallel-jaw closing simulation
// reports one soft contact at an arbitrary point of the touching segment).
const ObjectContext& ball_object() {
  static const ObjectContext ctx(geometry::make_icosphere(0.025, 2));
  return ctx;
}

geometry::TriangleMesh merge(const geometry::TriangleMesh& a, const geometry::TriangleMesh& b) {
  auto v = a.vertices();
  auto t = a.triangles();
  const auto off = static_cast<std::uint32_t>(v.size());
  v.insert(v.end(), b.vertices().begin(), b.vertices().end());
  for (auto tri : b.triangles()) t.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
  return geometry::TriangleMesh(std::move(v), std::move(t));
}

// A mug-like object: a closed body 10 cm across (too wide for an 8 cm parallel jaw) and a ring
// handle (tube 1.6 cm thick) standing beside it in the xz plane, 2 mm from the body.
constexpr double kBodyRadius = 0.05, kHandleMajor = 0.03, kHandleMinor = 0.008;
const Vec3 kHandleCentre(kBodyRadius + 0.002 + kHandleMajor + kHandleMinor, 0, 0);
geometry::TriangleMesh make_mug() {
  const auto body = geometry::make_cylinder(kBodyRadius, 0.1, 64);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
  const auto handle =
      geometry::make_torus(kHandleMajor, kHandleMinor, 48, 16).transformed(R, kHandleCentre);
  return merge(body, handle);
}

class GeneratorConformance : public ::testing::TestWithParam<std::string> {};

using testing::bounded;

TEST_P(GeneratorConformance, SameSeedSameCandidatesAndGrasps) {
  const auto& obj = ball_object();
  const auto a = plan_grasps(GetParam(), obj, franka(), bounded(7, 150));
  const auto b = plan_grasps(GetParam(), obj, franka(), bounded(7, 150));
  ASSERT_EQ(a.records.size(), b.records.size());
  ASSERT_GT(a.records.size(), 0u);
  for (std::size_t i = 0; i < a.records.size(); ++i) {
    EXPECT_EQ(a.records[i].candidate.start_point, b.records[i].candidate.start_point) << i;
    EXPECT_EQ(a.records[i].candidate.approach, b.records[i].candidate.approach) << i;
    EXPECT_EQ(a.records[i].candidate.roll, b.records[i].candidate.roll) << i;
    EXPECT_TRUE(a.records[i].pose.isApprox(b.records[i].pose, 0)) << i;
  }
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  EXPECT_EQ(a.seed, 7u);
  for (const auto& g : a.grasps) EXPECT_EQ(g.seed, 7u);
  const auto c = plan_grasps(GetParam(), obj, franka(), bounded(8, 150));
  bool differs = c.records.size() != a.records.size();
  for (std::size_t i = 0; !differs && i < a.records.size(); ++i)
    differs = a.records[i].candidate.start_point != c.records[i].candidate.start_point ||
              a.records[i].candidate.approach != c.records[i].candidate.approach;
  EXPECT_TRUE(differs) << "seed 8 gave the same candidates as seed 7";
}

TEST_P(GeneratorConformance, BudgetRespected) {
  // A denser object so that preparation and evaluation take real time.
  static const ObjectContext obj(geometry::make_icosphere(0.03, 5));
  PlanSettings s;
  s.n = 1000000;
  s.budget_s = 0.03;
  s.max_candidates = 100000000;
  const auto r = plan_grasps(GetParam(), obj, franka(), s);
  // Overrun: at most one candidate evaluation (a few ms; ~10× that under the sanitizers).
#ifdef __SANITIZE_ADDRESS__
  const double slack = 0.1;
#else
  const double slack = 0.02;
#endif
  EXPECT_LE(r.time_s, s.budget_s + slack);
  EXPECT_NE(r.status, Status::kOk);
}

TEST_P(GeneratorConformance, CandidatesInObjectFrameNearObjectAndNeverClosedInCollision) {
  const auto& obj = ball_object();
  const auto r = plan_grasps(GetParam(), obj, franka(), bounded(3, 200));
  const auto box = obj.mesh.bounds();
  for (const auto& rec : r.records) {
    const Vec3 p = rec.candidate.start_point;
    EXPECT_TRUE((p.array() >= box.min.array() - 0.005).all() &&
                (p.array() <= box.max.array() + 0.005).all())
        << p.transpose();
    EXPECT_NEAR(rec.candidate.approach.norm(), 1.0, 1e-12);
    // The pose the driver closed at: approach = TCP z, TCP on the approach line.
    EXPECT_TRUE(rec.pose.linear().col(2).isApprox(rec.candidate.approach, 1e-12));
    const Vec3 off = rec.pose.translation() - p;
    EXPECT_LT((off - off.dot(rec.candidate.approach) * rec.candidate.approach).norm(), 1e-9);
    if (!rec.collision_rejected) {
      // Independent check: the opened hand at that pose does not intersect the object.
      const auto cl = hand::close_hand(franka(), obj.mesh, obj.bvh, rec.pose);
      EXPECT_FALSE(cl.collision) << cl.collision_link;
    }
  }
}

TEST_P(GeneratorConformance, FindsDistinctForceClosureGraspsOnABall) {
  PlanSettings s;
  s.n = 10;
  s.budget_s = 5;
  s.seed = 1;
  const auto r = plan_grasps(GetParam(), ball_object(), franka(), s);
  EXPECT_EQ(r.status, Status::kOk) << r.candidates << " candidates";
  EXPECT_EQ(r.distinct_fc, 10);
  EXPECT_EQ(r.planner, GetParam());
  EXPECT_NEAR(r.fc_ratio, static_cast<double>(r.force_closure) / r.candidates, 1e-12);
  // The spatial hash against the obvious O(n²) check.
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    EXPECT_TRUE(r.grasps[i].quality.force_closure);
    EXPECT_GT(r.grasps[i].quality.epsilon, 0);
    EXPECT_EQ(r.grasps[i].planner, GetParam());
    for (std::size_t j = 0; j < i; ++j) EXPECT_TRUE(distinct(r.grasps[i].pose, r.grasps[j].pose));
  }
}

INSTANTIATE_TEST_SUITE_P(AllGenerators, GeneratorConformance,
                         ::testing::ValuesIn(generator_names()), [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// Typed settings: the defaults are what make_generator(name) uses; a changed field reaches the
// generator (its recorded settings) and changes its candidates; a bad value or a settings struct
// of another generator is an input error naming the planner.
TEST(GeneratorSettings, DefaultsAreTheNamedGeneratorsAndFieldsReachTheGenerator) {
  using nlohmann::json;
  EXPECT_EQ(make_generator("surface-normal", SurfaceNormalSettings{})->settings_json(),
            make_generator("surface-normal")->settings_json());
  EXPECT_EQ(make_generator("antipodal", AntipodalSettings{})->settings_json(),
            make_generator("antipodal")->settings_json());
  EXPECT_EQ(make_generator("primitives", PrimitivesSettings{})->settings_json(),
            make_generator("primitives")->settings_json());
  EXPECT_EQ(make_generator("medial", MedialSettings{})->settings_json(),
            make_generator("medial")->settings_json());
  EXPECT_EQ(make_generator("medial-grid", MedialGridSettings{})->settings_json(),
            make_generator("medial-grid")->settings_json());

  EXPECT_EQ(json::parse(make_generator("surface-normal", SurfaceNormalSettings{.depth = 0.02})
                            ->settings_json())["depth_m"],
            0.02);
  AntipodalSettings a;
  a.max_attempts = 7;
  EXPECT_EQ(json::parse(make_generator("antipodal", a)->settings_json())["max_attempts"], 7);
  PrimitivesSettings p;
  p.side_angles = 4;
  p.fit.max_primitives = 2;
  const json pj = json::parse(make_generator("primitives", p)->settings_json());
  EXPECT_EQ(pj["side_angles"], 4);
  EXPECT_EQ(pj["max_primitives"], 2);
  MedialSettings m;
  m.common.rounds = 3;
  m.tree_sites = false;
  const json mj = json::parse(make_generator("medial", m)->settings_json());
  EXPECT_EQ(mj["rounds"], 3);
  EXPECT_EQ(mj["tree_sites"], false);
  MedialGridSettings g;
  g.plane_inside = true;
  g.common.skip_repeats = false;
  const json gj = json::parse(make_generator("medial-grid", g)->settings_json());
  EXPECT_EQ(gj["plane_inside"], true);
  EXPECT_EQ(gj["skip_repeats"], false);

  // A deeper surface-normal start moves every candidate by the difference along its approach.
  auto first = [](const std::any& settings) {
    auto gen = make_generator("surface-normal", settings);
    gen->prepare(ball_object(), franka(), 3, Deadline());
    GraspCandidate c;
    EXPECT_TRUE(gen->next(c));
    return c;
  };
  const GraspCandidate c0 = first(SurfaceNormalSettings{});
  const GraspCandidate c1 = first(SurfaceNormalSettings{.depth = 0.03});
  EXPECT_EQ(c0.start_point, c1.start_point);
  EXPECT_DOUBLE_EQ(c1.depth - c0.depth, 0.02);

  EXPECT_THROW(make_generator("surface-normal", SurfaceNormalSettings{.depth = NAN}), InputError);
  AntipodalSettings bad;
  bad.cone_fraction = -1;
  EXPECT_THROW(make_generator("antipodal", bad), InputError);
  MedialSettings no_rounds;
  no_rounds.common.rounds = 0;
  EXPECT_THROW(make_generator("medial", no_rounds), InputError);
  try {
    make_generator("medial", MedialGridSettings{});
    ADD_FAILURE() << "settings of medial-grid accepted by medial";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("planner 'medial'"), std::string::npos) << e.what();
  }
}

TEST(PlanGrasps, DuplicatesAreCountedOnceWithTheSpatialHash) {
  // Force closure is counted per candidate, distinct grasps once per 1 cm / 15° cell.
  PlanSettings s;
  s.n = 1000000;
  s.max_candidates = 1500;
  s.record_candidates = true;
  // surface-normal on the ball repeats poses (its samples are random; the medial planners skip
  // poses they already proposed)
  const auto r = plan_grasps("surface-normal", ball_object(), franka(), s);
  long fc = 0, dist = 0;
  for (const auto& rec : r.records) fc += rec.force_closure, dist += rec.distinct;
  EXPECT_EQ(fc, r.force_closure);
  EXPECT_EQ(dist, r.distinct_fc);
  EXPECT_LT(r.distinct_fc, r.force_closure)
      << r.stats_json << " " << r.candidates << " " << r.missed << " " << r.collision_rejected;
  // Every FC candidate not kept is within 1 cm / 15° of a kept grasp.
  for (const auto& rec : r.records) {
    if (!rec.force_closure || rec.distinct) continue;
    bool near = false;
    for (const auto& g : r.grasps) near = near || !distinct(g.pose, rec.pose);
    EXPECT_TRUE(near);
  }
}

// PlanSettings::accept: refused grasps count in not_accepted, never among the grasps nor toward
// n, and the run goes on until n accepted ones.
TEST(PlanGrasps, AcceptRefusesGraspsWithoutCountingThem) {
  PlanSettings s;
  s.n = 10;
  s.seed = 4;
  long asked = 0;
  s.accept = [&asked](const Grasp& g) { return ++asked % 2 == 0 && g.quality.force_closure; };
  const auto r = plan_grasps("medial-grid", ball_object(), franka(), s);
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_EQ(r.distinct_fc, 10);
  EXPECT_EQ(r.not_accepted, 10);
  EXPECT_EQ(asked, 20);
  s.accept = [](const Grasp&) { return false; };
  s.max_candidates = 300;
  const auto none = plan_grasps("medial-grid", ball_object(), franka(), s);
  EXPECT_EQ(none.distinct_fc, 0);
  EXPECT_GT(none.not_accepted, 0);
  EXPECT_NE(none.status, Status::kOk);
  s.max_not_accepted = 3;
  const auto three = plan_grasps("medial-grid", ball_object(), franka(), s);
  EXPECT_EQ(three.not_accepted, 3);
  EXPECT_EQ(three.status, Status::kNoResult);
}

// The youBot gripper does not close below 16.4 mm: on a 10 mm plate the antipodal planner
// pairs only the 30 mm sides (its pairs through the thickness would never be touched by both).
TEST(Antipodal, PairsNarrowerThanTheClosedJawAreDropped) {
  const hand::HandModel youbot = hand::load_hand_by_name("youbot_gripper");
  EXPECT_NEAR(hand::closed_aperture(youbot), 0.0394 - 2 * 0.0115, 1e-9);
  EXPECT_EQ(hand::closed_aperture(franka()), 0.0);
  const ObjectContext plate(geometry::make_box(Vec3(0.01, 0.03, 0.03), 2));
  PlanSettings s;
  s.n = 1000000;
  s.max_candidates = 200;
  s.record_candidates = true;
  auto count_across = [&](bool respect) {
    AntipodalSettings a;
    a.respect_closed_aperture = respect;
    auto gen = make_generator("antipodal", a);
    const auto r = plan_grasps(*gen, plate, youbot, s);
    long across = 0;
    for (const auto& rec : r.records)
      across += std::abs(candidate_tcp_pose(rec.candidate, 0).linear().col(1).x()) > 0.9;
    return std::pair{across, r.records.size()};
  };
  const auto [kept_across, kept_n] = count_across(true);
  const auto [all_across, all_n] = count_across(false);
  EXPECT_EQ(kept_n, 200u);
  EXPECT_EQ(kept_across, 0);
  EXPECT_GT(all_across, 20);
  // An 8 mm cube has no pair as wide as the closed jaw: the narrower pairs come after all.
  const ObjectContext cube(geometry::make_box(Vec3(0.008, 0.008, 0.008), 2));
  auto gen = make_generator("antipodal");
  s.max_candidates = 20;
  const auto r = plan_grasps(*gen, cube, youbot, s);
  EXPECT_EQ(r.candidates, 20);
  EXPECT_NE(r.stats_json.find("\"narrow_pairs\":true"), std::string::npos) << r.stats_json;
}

// Medial balls against analytic medial axes. Tolerance: 2 % of the shape's smallest size
// (faceting of the generated meshes and the denoising angle).
TEST(MedialBalls, SphereBallsAreTheSphere) {
  const double R = 0.03;
  const ObjectContext obj(geometry::make_icosphere(R, 4));
  MedialBallSettings ms;
  ms.samples = 200;  // every centre is equidistant from the whole sphere: the slowest case
  const auto mb = compute_medial_balls(obj.mesh, obj.bvh, obj.rays, ms, 1);
  ASSERT_EQ(mb.balls.size(), 200u);
  for (const auto& b : mb.balls) {
    EXPECT_LT(b.center.norm(), 0.02 * R);
    EXPECT_NEAR(b.radius, R, 0.02 * R);
  }
}

TEST(MedialBalls, BoxBallsLieOnItsMedialAxis) {
  const Vec3 h(0.02, 0.03, 0.04);  // half sizes
  const ObjectContext obj(geometry::make_box(2 * h, 2));
  const auto mb = compute_medial_balls(obj.mesh, obj.bvh, obj.rays, {}, 2);
  const double tol = 0.02 * 2 * h.minCoeff();
  int far_from_axis = 0;
  for (const auto& b : mb.balls) {
    std::array<double, 6> d;
    for (int k = 0; k < 3; ++k) {
      d[2 * k] = h[k] - b.center[k];
      d[2 * k + 1] = h[k] + b.center[k];
    }
    std::sort(d.begin(), d.end());
    EXPECT_NEAR(b.radius, d[0], tol);    // inscribed: touches the nearest face
    far_from_axis += d[1] - d[0] > tol;  // medial: a second face as near
  }
  EXPECT_EQ(far_from_axis, 0) << "of " << mb.balls.size();
}

// A shallow open tray (a box without its top face): with open_surface every kept ball is a
// ball of the closed box (centre inside, touching its nearest remaining face); none grew out
// through the opening. Without it, balls from the bottom rest on the rim, centres above it.
TEST(MedialBalls, OpenBoxBallsStayInside) {
  const Vec3 h(0.04, 0.05, 0.01);
  const auto box = geometry::make_box(2 * h, 2);
  std::vector<geometry::Tri> kept;
  for (std::size_t f = 0; f < box.triangles().size(); ++f)
    if (box.face_normal(f).z() < 0.5) kept.push_back(box.triangles()[f]);  // drop the +z face
  ASSERT_LT(kept.size(), box.triangles().size());
  const ObjectContext obj(geometry::TriangleMesh(box.vertices(), kept));
  ASSERT_TRUE(obj.open_oriented);
  MedialBallSettings ms;
  ms.open_surface = true;
  const auto mb = compute_medial_balls(obj.mesh, obj.bvh, obj.rays, ms, 5);
  ASSERT_GT(mb.balls.size(), 200u) << "rejected " << mb.rejected;
  const double tol = 0.02 * 2 * h.minCoeff();
  for (const auto& b : mb.balls) {
    double nearest = 1e9;  // distance to the five remaining faces
    for (int k = 0; k < 3; ++k) {
      nearest = std::min(nearest, h[k] + b.center[k]);
      if (k < 2) nearest = std::min(nearest, h[k] - b.center[k]);
    }
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(b.center[k]), h[k]) << b.center.transpose();
    EXPECT_NEAR(b.radius, nearest, tol) << b.center.transpose();
  }
  ms.open_surface = false;
  const auto loose = compute_medial_balls(obj.mesh, obj.bvh, obj.rays, ms, 5);
  int outside = 0;
  for (const auto& b : loose.balls) outside += b.center.z() > h.z();
  EXPECT_GT(outside, 0) << "the test box should let unfiltered balls escape";
}

TEST(MedialBalls, CylinderBallsLieOnItsMedialAxis) {
  const double R = 0.02, H = 0.1;
  const ObjectContext obj(geometry::make_cylinder(R, H, 128));
  const auto mb = compute_medial_balls(obj.mesh, obj.bvh, obj.rays, {}, 3);
  const double tol = 0.02 * 2 * R;
  int off_axis = 0;
  for (const auto& b : mb.balls) {
    const double rho = std::hypot(b.center.x(), b.center.y());
    const double side = R - rho, cap = H / 2 - std::abs(b.center.z());
    EXPECT_NEAR(b.radius, std::min(side, cap), tol);
    // On the axis (the ball touches the side all round) or on the cones side = cap.
    off_axis += !(rho < tol || std::abs(side - cap) < tol);
  }
  EXPECT_EQ(off_axis, 0) << "of " << mb.balls.size();
}

// A closed surface of revolution about z from a profile of (radius, z) points, bottom to top
// (first and last radius 0: the poles).
geometry::TriangleMesh make_lathe(const std::vector<Eigen::Vector2d>& profile, int segments) {
  std::vector<Vec3> v;
  std::vector<geometry::Tri> t;
  const auto n = static_cast<std::uint32_t>(segments);
  v.emplace_back(0, 0, profile.front().y());
  for (std::size_t i = 1; i + 1 < profile.size(); ++i)
    for (std::uint32_t k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      v.emplace_back(profile[i].x() * std::cos(a), profile[i].x() * std::sin(a), profile[i].y());
    }
  v.emplace_back(0, 0, profile.back().y());
  const auto rings = static_cast<std::uint32_t>(profile.size() - 2);
  auto at = [&](std::uint32_t ring, std::uint32_t k) { return 1 + ring * n + k % n; };
  for (std::uint32_t k = 0; k < n; ++k) t.push_back({0, at(0, k + 1), at(0, k)});
  for (std::uint32_t r = 0; r + 1 < rings; ++r)
    for (std::uint32_t k = 0; k < n; ++k) {
      t.push_back({at(r, k), at(r, k + 1), at(r + 1, k + 1)});
      t.push_back({at(r, k), at(r + 1, k + 1), at(r + 1, k)});
    }
  const auto top = static_cast<std::uint32_t>(v.size() - 1);
  for (std::uint32_t k = 0; k < n; ++k) t.push_back({top, at(rings - 1, k), at(rings - 1, k + 1)});
  return geometry::TriangleMesh(v, t);
}

// A mushroom's cap: a disc 6 cm across and 1.2 cm thick with a rounded rim. No inscribed ball
// is wider than 1.2 cm (its sites pinch the thickness), yet the parallel jaw (8 cm) also fits
// across the disc's circle: only the revolution slices about its axis propose that (without
// them no grasp touches the rim's equator; measured: 0 of 60 for both planners), so some grasps
// hold the cap at its equator with both pads.
TEST(MedialPlanners, GraspACapAcrossItsCircleAboutTheSymmetryAxis) {
  std::vector<Eigen::Vector2d> profile = {{0, 0.02}, {0.012, 0.02}, {0.024, 0.02}};
  for (int k = 0; k <= 12; ++k) {  // the rim: a half ellipse, semi-axes 6 mm (r) × 6 mm (z)
    const double a = -M_PI / 2 + M_PI * k / 12;
    profile.emplace_back(0.024 + 0.006 * std::cos(a), 0.026 + 0.006 * std::sin(a));
  }
  profile.emplace_back(0, 0.032);
  const ObjectContext part(make_lathe(profile, 96));
  ASSERT_TRUE(part.solid);
  PlanSettings s;
  s.n = 60;
  s.budget_s = 20;
  s.seed = 3;
  for (const char* planner : {"medial", "medial-grid"}) {
    const auto r = plan_grasps(planner, part, franka(), s);
    EXPECT_GT(nlohmann::json::parse(r.stats_json)["sites_revolution"].get<long>(), 0) << planner;
    int equator = 0;
    for (const auto& g : r.grasps) {
      int touching = 0;
      for (const auto& c : g.contacts)
        touching +=
            std::hypot(c.point.x(), c.point.y()) > 0.0285 && std::abs(c.point.z() - 0.026) < 0.003;
      equator += touching >= 2;
    }
    EXPECT_GE(equator, 5) << planner << ": " << r.distinct_fc << " grasps, " << r.stats_json;
  }
}

// A plus-shaped bar (two 1.6 cm square bars 12 cm long crossing at their middles): the
// medial centres' spanning tree has its four spikes along the arms, and the medial planner
// takes arms from beyond their tips (approach along the arm, toward the centre).
TEST(MedialPlanners, ApproachSpikesFromTheirTips) {
  const double a = 0.06, w = 0.008;
  const std::vector<Eigen::Vector2d> plus = {{a, -w},  {a, w},   {w, w},  {w, a},
                                             {-w, a},  {-w, w},  {-a, w}, {-a, -w},
                                             {-w, -w}, {-w, -a}, {w, -a}, {w, -w}};
  const ObjectContext part(geometry::make_prism(plus, 2 * w));
  ASSERT_TRUE(part.solid);
  PlanSettings s;
  s.n = 60;
  s.budget_s = 20;
  s.seed = 5;
  const auto r = plan_grasps("medial", part, franka(), s);
  const auto stats = nlohmann::json::parse(r.stats_json);
  EXPECT_GE(stats["sites_spike_tips"].get<long>(), 4) << r.stats_json;
  int from_tip = 0;
  for (const auto& g : r.grasps) {
    const Vec3 z = g.pose.linear().col(2), p = g.pose.translation();
    // Along an arm (x or y), toward the centre, the TCP out on that arm.
    from_tip += (std::abs(z.x()) > 0.97 && z.x() * p.x() < 0 && std::abs(p.x()) > 0.03) ||
                (std::abs(z.y()) > 0.97 && z.y() * p.y() < 0 && std::abs(p.y()) > 0.03);
  }
  EXPECT_GE(from_tip, 6) << r.distinct_fc << " grasps";  // measured: 9 (3 without the tips)
}

TEST(MedialGrid, FindsHandleGraspsOnAMugWhoseBodyIsTooWide) {
  const ObjectContext mug(make_mug());
  ASSERT_TRUE(mug.solid);
  PlanSettings s;
  s.n = 10;
  s.budget_s = 5;
  s.seed = 4;
  const auto r = plan_grasps("medial-grid", mug, franka(), s);
  ASSERT_EQ(r.distinct_fc, 10) << r.stats_json << " candidates " << r.candidates << " missed "
                               << r.missed << " collision " << r.collision_rejected << " fc "
                               << r.force_closure;
  for (const auto& g : r.grasps) {
    for (const auto& c : g.contacts) {
      // distance from the handle's tube centre circle (in the xz plane around kHandleCentre)
      const Vec3 q = c.point - kHandleCentre;
      const double ring = std::hypot(std::hypot(q.x(), q.z()) - kHandleMajor, q.y());
      EXPECT_NEAR(ring, kHandleMinor, 0.002) << c.point.transpose();
    }
  }
  // The body alone: every medial ball is wider than the hand opens, so no site at all.
  const ObjectContext body(geometry::make_cylinder(kBodyRadius, 0.1, 64));
  const auto rb = plan_grasps("medial-grid", body, franka(), s);
  EXPECT_EQ(rb.distinct_fc, 0);
  EXPECT_EQ(rb.status, Status::kNoResult);
}

TEST(PlanGrasps, BadInput) {
  const auto& obj = ball_object();
  PlanSettings s;
  s.n = 0;
  EXPECT_THROW(plan_grasps("surface-normal", obj, franka(), s), InputError);
  s.n = 5;
  s.budget_s = 0;
  EXPECT_THROW(plan_grasps("surface-normal", obj, franka(), s), InputError);
  s.budget_s = 1;
  try {
    plan_grasps("simulated-annealing", obj, franka(), s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("medial-grid"), std::string::npos) << e.what();
  }
  s.preshape = "wide";
  EXPECT_THROW(plan_grasps("antipodal", obj, franka(), s), InputError);
  s.preshape.clear();
  // An open box (one face missing) is no solid, but consistently outward-oriented: the medial
  // planners use it (open-surface balls, below); the same box turned inside out has negative
  // signed volume and gets the clear error. The sampling planners work on both.
  const auto box = geometry::make_box(Vec3(0.04, 0.04, 0.06));
  std::vector<geometry::Tri> tris(box.triangles().begin() + 2, box.triangles().end());
  const ObjectContext open(geometry::TriangleMesh(box.vertices(), tris));
  EXPECT_FALSE(open.solid);
  EXPECT_TRUE(open.open_oriented);
  for (auto& t : tris) std::swap(t[1], t[2]);
  const ObjectContext inverted(geometry::TriangleMesh(box.vertices(), tris));
  EXPECT_FALSE(inverted.open_oriented);
  for (const char* p : {"medial", "medial-grid"}) {
    EXPECT_NO_THROW(plan_grasps(p, open, franka(), s)) << p;
    try {
      plan_grasps(p, inverted, franka(), s);
      FAIL() << p;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("mesh repair"), std::string::npos) << e.what();
    }
  }
  for (const auto* obj : {&open, &inverted}) {
    EXPECT_NO_THROW(plan_grasps("surface-normal", *obj, franka(), s));
    EXPECT_NO_THROW(plan_grasps("antipodal", *obj, franka(), s));
  }
  EXPECT_THROW(ObjectContext(geometry::TriangleMesh()), InputError);
}

TEST(CandidatePose, RollTurnsTheClosingAxis) {
  GraspCandidate c;
  c.approach = Vec3(0.3, -0.2, 0.9).normalized();
  const Vec3 closing = c.approach.cross(Vec3(1, 2, 3)).normalized();
  c.roll = roll_for_closing(c.approach, closing);
  const Pose p = candidate_tcp_pose(c, 0.01);
  EXPECT_TRUE(p.linear().col(1).isApprox(closing, 1e-12));
  EXPECT_TRUE(p.linear().col(2).isApprox(c.approach, 1e-12));
  EXPECT_NEAR(p.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(p.translation().isApprox(0.01 * c.approach, 1e-12));
}

}  // namespace
}  // namespace pickplan::grasp
