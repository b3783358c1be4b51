#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numbers>

#include "pickplan/core/rng.hpp"
#include "pickplan/quality/epsilon.hpp"

#include "allocation_counter.hpp"

namespace pickplan::quality {
namespace {

using Vec6 = Wrench;
constexpr double kPi = std::numbers::pi;

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

std::vector<Vec6> cross_polytope() {
  std::vector<Vec6> p;
  for (int k = 0; k < 6; ++k) {
    p.push_back(Vec6::Unit(k));
    p.push_back(-Vec6::Unit(k));
  }
  return p;
}

std::vector<Vec6> hypercube(const Vec6& shift = Vec6::Zero()) {
  std::vector<Vec6> p;
  for (int m = 0; m < 64; ++m) {
    Vec6 v;
    for (int k = 0; k < 6; ++k) v[k] = (m >> k) & 1 ? 1.0 : -1.0;
    p.push_back(v + shift);
  }
  return p;
}

TEST(Epsilon, KnownPolytopes) {
  QualityWorkspace ws;
  auto r = epsilon_of_points(cross_polytope(), 1e-12, ws);
  EXPECT_TRUE(r.force_closure);
  EXPECT_NEAR(r.epsilon, 1.0 / std::sqrt(6.0), 1e-14);
  EXPECT_NEAR(epsilon_of_points_qhull(cross_polytope(), 1e-12).epsilon, 1.0 / std::sqrt(6.0),
              1e-14);
  r = epsilon_of_points(hypercube(), 1e-12, ws);
  EXPECT_NEAR(r.epsilon, 1.0, 1e-14);
  // Shifted so the origin is 0.25 from a face: ε = 0.25.
  Vec6 shift = Vec6::Zero();
  shift[3] = 0.75;
  EXPECT_NEAR(epsilon_of_points(hypercube(shift), 1e-12, ws).epsilon, 0.25, 1e-14);
  // Origin outside.
  shift[3] = 1.5;
  r = epsilon_of_points(hypercube(shift), 1e-12, ws);
  EXPECT_FALSE(r.force_closure);
  EXPECT_EQ(r.epsilon, 0.0);
  // Origin exactly on a face: not force closure.
  shift[3] = 1.0;
  EXPECT_FALSE(epsilon_of_points(hypercube(shift), 1e-12, ws).force_closure);
  EXPECT_FALSE(epsilon_of_points_qhull(hypercube(shift), 1e-12).force_closure);
  // Flat: no extent along axis 5.
  auto flat = hypercube();
  for (auto& p : flat) p[5] = 0;
  EXPECT_FALSE(epsilon_of_points(flat, 1e-12, ws).force_closure);
  EXPECT_FALSE(epsilon_of_points_qhull(flat, 1e-12).force_closure);
}

TEST(Epsilon, RandomRotatedCrossPolytopes) {
  Rng rng(1);
  QualityWorkspace ws;
  for (int t = 0; t < 200; ++t) {
    Eigen::Matrix<double, 6, 6> A;
    for (int i = 0; i < 36; ++i) A.data()[i] = rng.normal();
    const Eigen::Matrix<double, 6, 6> Q =
        Eigen::HouseholderQR<Eigen::Matrix<double, 6, 6>>(A).householderQ();
    const double s = rng.uniform(0.1, 10);
    std::vector<Vec6> p;
    for (const auto& v : cross_polytope()) p.push_back(s * Q * v);
    EXPECT_LT(rel(epsilon_of_points(p, 1e-12, ws).epsilon, s / std::sqrt(6.0)), 1e-12);
  }
}

QualitySettings settings(double rho = 0.05) {
  QualitySettings s;
  s.wrench.torque_radius = rho;
  return s;
}

Contact contact(const Vec3& p, const Vec3& n, double mu, bool soft = false, double gamma = 0) {
  Contact c;
  c.point = p;
  c.normal = n.normalized();
  c.friction = mu;
  c.model = soft ? ContactModel::kSoftFinger : ContactModel::kPointWithFriction;
  c.torsional_friction = gamma;
  return c;
}

TEST(Epsilon, AntipodalPointContactsOnSphereAreNotForceClosure) {
  const double r = 0.04;
  std::vector<Contact> c = {contact({r, 0, 0}, {-1, 0, 0}, 0.5),
                            contact({-r, 0, 0}, {1, 0, 0}, 0.5)};
  QualityWorkspace ws;
  const auto s = settings(r);
  const auto q = evaluate_epsilon(c, s, ws);
  EXPECT_FALSE(q.force_closure);  // nothing resists torque about the x axis
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_FALSE(evaluate_epsilon_qhull(c, s).force_closure);
  EXPECT_FALSE(is_force_closure(c, s, ws));
  // Soft fingers resist that torque: force closure.
  c[0] = contact({r, 0, 0}, {-1, 0, 0}, 0.5, true, 0.005);
  c[1] = contact({-r, 0, 0}, {1, 0, 0}, 0.5, true, 0.005);
  const auto soft = evaluate_epsilon(c, s, ws);
  EXPECT_TRUE(soft.force_closure);
  EXPECT_GT(soft.epsilon, 0);
  EXPECT_LT(rel(soft.epsilon, evaluate_epsilon_qhull(c, s).epsilon), 1e-9);
  EXPECT_TRUE(is_force_closure(c, s, ws));
}

TEST(Epsilon, TwoFlatPadsOnABoxAreForceClosure) {
  // Each pad touches a face of a 6 cm cube as a square patch: 4 contacts per pad.
  const double h = 0.03, a = 0.01;
  std::vector<Contact> c;
  for (double sy : {-a, a}) {
    for (double sz : {-a, a}) {
      c.push_back(contact({h, sy, sz}, {-1, 0, 0}, 0.5));
      c.push_back(contact({-h, sy, sz}, {1, 0, 0}, 0.5));
    }
  }
  QualityWorkspace ws;
  const auto s = settings(std::sqrt(3.0) * h);
  const auto q = evaluate_epsilon(c, s, ws);
  EXPECT_TRUE(q.force_closure);
  EXPECT_LT(rel(q.epsilon, evaluate_epsilon_qhull(c, s).epsilon), 1e-9);
  // Shrinking the patch to a point destroys force closure.
  std::vector<Contact> points = {contact({h, 0, 0}, {-1, 0, 0}, 0.5),
                                 contact({-h, 0, 0}, {1, 0, 0}, 0.5)};
  EXPECT_FALSE(evaluate_epsilon(points, s, ws).force_closure);
}

// Three fingers 120° apart on the equator of a sphere of radius r, pushing to its centre.
std::vector<Contact> three_finger_grasp(double r, double mu) {
  std::vector<Contact> c;
  for (int i = 0; i < 3; ++i) {
    const double th = 2 * kPi * i / 3;
    const Vec3 p(r * std::cos(th), r * std::sin(th), 0);
    c.push_back(contact(p, -p, mu));
  }
  return c;
}

TEST(Epsilon, SymmetricThreeFingerGrasp) {
  const double r = 0.05;
  std::vector<Contact> c = three_finger_grasp(r, 0.5);
  QualityWorkspace ws;
  const auto s = settings(r);
  const auto q = evaluate_epsilon(c, s, ws);
  EXPECT_TRUE(q.force_closure);
  EXPECT_LT(rel(q.epsilon, evaluate_epsilon_qhull(c, s).epsilon), 1e-9);
  // Rotating the hand by 120° about z maps the grasp onto itself: same ε; any rotation of
  // the whole grasp keeps ε.
  for (double turn : {2 * kPi / 3, 0.3}) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(turn, Vec3::UnitZ()).toRotationMatrix();
    std::vector<Contact> rc = c;
    for (auto& x : rc) {
      x.point = R * x.point;
      x.normal = R * x.normal;
    }
    EXPECT_LT(rel(evaluate_epsilon(rc, s, ws).epsilon, q.epsilon), 1e-9);
  }
  // Without friction three contacts cannot be force closure.
  for (auto& x : c) x.friction = 0;
  EXPECT_FALSE(evaluate_epsilon(c, s, ws).force_closure);
}

std::vector<Contact> random_contacts(Rng& rng, int n) {
  std::vector<Contact> c;
  for (int i = 0; i < n; ++i) {
    Vec3 p(rng.normal(), rng.normal(), rng.normal());
    p.normalize();
    Vec3 nrm = -p + 0.3 * Vec3(rng.normal(), rng.normal(), rng.normal());
    const bool soft = rng.uniform() < 0.25;
    c.push_back(contact(p * rng.uniform(0.02, 0.08), nrm, rng.uniform(0.05, 1.2), soft,
                        soft ? rng.uniform(0.0, 0.01) : 0.0));
  }
  return c;
}

TEST(Epsilon, InvariantUnderRigidMotionOfWholeGrasp) {
  Rng rng(2);
  QualityWorkspace ws;
  for (int t = 0; t < 300; ++t) {
    const auto c = random_contacts(rng, 2 + static_cast<int>(rng.uniform_int(8)));
    QualitySettings s = settings(0.08);
    s.norm = t % 2 ? QualityNorm::kLinf : QualityNorm::kL1;
    const auto q = evaluate_epsilon(c, s, ws);
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal())
            .normalized()
            .toRotationMatrix();
    const Vec3 tr(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    std::vector<Contact> moved = c;
    for (auto& x : moved) {
      x.point = R * x.point + tr;
      x.normal = R * x.normal;
    }
    QualitySettings sm = s;
    sm.wrench.torque_center = tr;
    const auto qm = evaluate_epsilon(moved, sm, ws);
    ASSERT_EQ(q.force_closure, qm.force_closure) << t;
    if (q.force_closure) {
      EXPECT_LT(rel(qm.epsilon, q.epsilon), 1e-9) << t;
    }
  }
}

TEST(Epsilon, MonotoneInFriction) {
  Rng rng(3);
  QualityWorkspace ws;
  for (int t = 0; t < 100; ++t) {
    auto c = random_contacts(rng, 3 + static_cast<int>(rng.uniform_int(4)));
    for (auto& x : c) x.friction = 0.05;
    double last = -1;
    for (double mu : {0.05, 0.1, 0.2, 0.4, 0.8, 1.6}) {
      for (auto& x : c) x.friction = mu;
      const double e = evaluate_epsilon(c, settings(0.08), ws).epsilon;
      EXPECT_GE(e, last - 1e-12) << t << " mu=" << mu;
      last = e;
    }
  }
}

// The cross-check the issue asks for: fast ε = Qhull ε to 1e-9 relative and the same
// force-closure verdict on ≥ 10,000 random contact sets (2–20 contacts, random μ).
// PICKPLAN_QUALITY_CROSSCHECK_SETS overrides the count (the sanitizer preset uses fewer).
TEST(Epsilon, MatchesQhullOnRandomContactSets) {
  int sets = 10000;
  if (const char* e = std::getenv("PICKPLAN_QUALITY_CROSSCHECK_SETS")) sets = std::atoi(e);
  Rng rng(4);
  QualityWorkspace ws;
  int fc = 0;
  for (int t = 0; t < sets; ++t) {
    const int n = 2 + static_cast<int>(rng.uniform_int(19));
    const auto c = random_contacts(rng, n);
    const auto s = settings(0.08);
    const auto fast = evaluate_epsilon(c, s, ws);
    const auto ref = evaluate_epsilon_qhull(c, s);
    ASSERT_EQ(fast.status, Status::kOk);
    ASSERT_EQ(fast.force_closure, ref.force_closure) << "set " << t << " n=" << n;
    ASSERT_EQ(is_force_closure(c, s, ws), ref.force_closure) << "set " << t;
    if (ref.force_closure) {
      ++fc;
      ASSERT_LT(rel(fast.epsilon, ref.epsilon), 1e-9) << "set " << t << " n=" << n;
    }
  }
  EXPECT_GT(fc, sets / 4);  // the sample must exercise both verdicts
  EXPECT_LT(fc, sets);
}

TEST(Epsilon, LinfMatchesQhullMinkowskiSum) {
  Rng rng(5);
  QualityWorkspace ws;
  int fc = 0;
  for (int t = 0; t < 200; ++t) {
    const auto c = random_contacts(rng, 2 + static_cast<int>(rng.uniform_int(2)));
    QualitySettings s = settings(0.08);
    s.norm = QualityNorm::kLinf;
    s.wrench.cone_edges = 4;
    const auto fast = evaluate_epsilon(c, s, ws);
    const auto ref = evaluate_epsilon_qhull(c, s);
    ASSERT_EQ(fast.force_closure, ref.force_closure) << t;
    if (ref.force_closure) {
      ++fc;
      EXPECT_LT(rel(fast.epsilon, ref.epsilon), 1e-9) << t;
      // The L∞ space contains the L1 space: ε∞ ≥ ε1.
      QualitySettings s1 = s;
      s1.norm = QualityNorm::kL1;
      EXPECT_GE(fast.epsilon, evaluate_epsilon(c, s1, ws).epsilon - 1e-12);
    }
  }
  EXPECT_GT(fc, 20);
}

TEST(Epsilon, HotPathDoesNotAllocateOnceWarm) {
  Rng rng(6);
  QualityWorkspace ws;
  std::vector<std::vector<Contact>> sets;
  for (int t = 0; t < 50; ++t) sets.push_back(random_contacts(rng, 4 + t % 8));
  const auto s = settings(0.08);
  for (int warm = 0; warm < 3; ++warm) {
    for (const auto& c : sets) (void)evaluate_epsilon(c, s, ws);
  }
  const long before = g_allocations.load();
  for (const auto& c : sets) (void)evaluate_epsilon(c, s, ws);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(WrenchSpace, VolumeGrowsWithFrictionAndBadInputThrows) {
  const double r = 0.05;
  std::vector<Contact> c = three_finger_grasp(r, 0.3);
  WrenchSpaceSettings w;
  w.torque_radius = r;
  const double v1 = wrench_space_volume(c, w);
  for (auto& x : c) x.friction = 0.6;
  const double v2 = wrench_space_volume(c, w);
  EXPECT_GT(v1, 0);
  EXPECT_GT(v2, v1);
  QualityWorkspace ws;
  c[0].normal = Vec3::Zero();
  EXPECT_THROW(evaluate_epsilon(c, settings(r), ws), InputError);
  c[0].normal = Vec3(1, 0, 0);
  c[0].friction = -1;
  EXPECT_THROW(evaluate_epsilon(c, settings(r), ws), InputError);
  c[0].friction = 0.5;
  EXPECT_THROW(evaluate_epsilon(c, settings(0), ws), InputError);
}

}  // namespace
}  // namespace pickplan::quality
