// Analytic cases: volume, centre of mass and inertia of generated shapes against formulas.
#include "pickplan/geometry/mass_properties.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return q.normalized().toRotationMatrix();
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

TEST(MassProperties, BoxIsExact) {
  const Vec3 s(0.3, 0.2, 0.1);
  for (int n : {1, 3}) {
    const auto mesh = make_box(s, n);
    const auto rep = validate_mesh(mesh);
    ASSERT_TRUE(rep.solid) << "n=" << n;
    const double rho = 2700;
    const auto m = compute_mass_properties(mesh, rho);
    const double V = s.prod(), M = rho * V;
    EXPECT_LT(rel(m.volume, V), 1e-9);
    EXPECT_LT(m.center_of_mass.norm(), 1e-12);
    EXPECT_LT(rel(m.inertia(0, 0), M / 12 * (s.y() * s.y() + s.z() * s.z())), 1e-9);
    EXPECT_LT(rel(m.inertia(1, 1), M / 12 * (s.x() * s.x() + s.z() * s.z())), 1e-9);
    EXPECT_LT(rel(m.inertia(2, 2), M / 12 * (s.x() * s.x() + s.y() * s.y())), 1e-9);
    EXPECT_LT(std::abs(m.inertia(0, 1)) + std::abs(m.inertia(0, 2)) + std::abs(m.inertia(1, 2)),
              1e-9 * m.inertia(2, 2));
    EXPECT_LT(rel(m.surface_area, 2 * (s.x() * s.y() + s.y() * s.z() + s.x() * s.z())), 1e-12);
  }
}

TEST(MassProperties, MovedBoxFollowsTheRigidMotion) {
  Rng rng(3);
  const Vec3 s(0.05, 0.12, 0.07);
  const auto base = compute_mass_properties(make_box(s, 2), 1000);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Matrix3d R = random_rotation(rng);
    const Vec3 t(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const auto m = compute_mass_properties(make_box(s, 2).transformed(R, t), 1000);
    EXPECT_LT(rel(m.volume, base.volume), 1e-9);
    EXPECT_LT((m.center_of_mass - t).norm(), 1e-9 * t.norm());
    const Eigen::Matrix3d expected = R * base.inertia * R.transpose();
    EXPECT_LT((m.inertia - expected).norm(), 1e-9 * base.inertia.norm());
  }
}

// Curved shapes: the mesh is inscribed (vertices on the surface), so the error is bounded by
// area × sagitta, where the sagitta is the largest gap between a flat face and the surface.
TEST(MassProperties, SphereWithinDiscretisationBound) {
  const double r = 0.04;
  for (int sub : {2, 3, 4}) {
    const auto mesh = make_icosphere(r, sub);
    ASSERT_TRUE(validate_mesh(mesh).solid);
    const auto m = compute_mass_properties(mesh, 1000);
    // Longest edge bounds the circumradius of a face; sagitta ≤ edge²/(2r)... use edge²/r.
    double edge = 0;
    for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
      edge = std::max(edge, (mesh.corner(f, 0) - mesh.corner(f, 1)).norm());
    }
    const double sag = edge * edge / r;
    const double V = 4.0 / 3.0 * kPi * r * r * r, A = 4 * kPi * r * r;
    EXPECT_LT(m.volume, V);  // inscribed: strictly inside
    EXPECT_LT(V - m.volume, A * sag) << "sub=" << sub;
    EXPECT_LT(m.center_of_mass.norm(), 1e-12);
    const double I = 2.0 / 5.0 * 1000 * V * r * r;
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(std::abs(m.inertia(k, k) - I), 5 * I * sag / r) << "sub=" << sub;
    }
  }
}

TEST(MassProperties, CylinderWithinDiscretisationBound) {
  const double r = 0.03, h = 0.12;
  for (int n : {16, 64, 256}) {
    const auto m = compute_mass_properties(make_cylinder(r, h, n), 1000);
    // Exact polygon-prism volume, and the bound against the true circle.
    const double Vpoly = 0.5 * n * r * r * std::sin(2 * kPi / n) * h;
    EXPECT_LT(rel(m.volume, Vpoly), 1e-12);
    const double V = kPi * r * r * h;
    const double sag = r * (1 - std::cos(kPi / n));
    EXPECT_LT(V - m.volume, (2 * kPi * r * h + 2 * kPi * r * r) * sag);
    const double M = 1000 * V;
    const double Izz = 0.5 * M * r * r, Ixx = M * (3 * r * r + h * h) / 12;
    EXPECT_LT(rel(m.inertia(2, 2), Izz), 6 * sag / r);
    EXPECT_LT(rel(m.inertia(0, 0), Ixx), 6 * sag / r);
    EXPECT_LT(m.center_of_mass.norm(), 1e-12);
  }
}

TEST(MassProperties, TorusWithinDiscretisationBound) {
  const double R = 0.05, a = 0.015;
  for (int n : {24, 96}) {
    const auto mesh = make_torus(R, a, 2 * n, n);
    const auto rep = validate_mesh(mesh);
    ASSERT_TRUE(rep.solid);
    const auto m = compute_mass_properties(mesh, 1000);
    const double V = 2 * kPi * kPi * R * a * a, A = 4 * kPi * kPi * R * a;
    const double sag = R * (1 - std::cos(kPi / (2 * n))) + a * (1 - std::cos(kPi / n));
    EXPECT_LT(std::abs(V - m.volume), A * sag * 2);
    const double M = 1000 * V;
    const double Izz = M * (R * R + 0.75 * a * a), Ixx = M * (0.5 * R * R + 0.625 * a * a);
    EXPECT_LT(rel(m.inertia(2, 2), Izz), 10 * sag / a);
    EXPECT_LT(rel(m.inertia(0, 0), Ixx), 10 * sag / a);
  }
}

TEST(MassProperties, OffsetSphereCentreOfMass) {
  const Vec3 c(1.5, -2.0, 0.25);
  const auto m =
      compute_mass_properties(make_icosphere(0.1, 3).transformed(Eigen::Matrix3d::Identity(), c));
  EXPECT_LT((m.center_of_mass - c).norm(), 1e-12);
}

TEST(MassProperties, InwardMeshHasNegativeVolume) {
  const auto box = make_box(Vec3(1, 2, 3));
  std::vector<Tri> flipped = box.triangles();
  for (auto& t : flipped) std::swap(t[1], t[2]);
  const TriangleMesh inward(box.vertices(), flipped);
  EXPECT_NEAR(compute_mass_properties(inward).volume, -6.0, 1e-12);
}

TEST(MassProperties, RejectsBadInput) {
  const auto box = make_box(Vec3(1, 1, 1));
  EXPECT_THROW(compute_mass_properties(box, -1), InputError);
  EXPECT_THROW(compute_mass_properties(box, std::nan("")), InputError);
  std::vector<Vec3> v = box.vertices();
  v[0].x() = std::nan("");
  EXPECT_THROW(compute_mass_properties(TriangleMesh(v, box.triangles())), InputError);
}

}  // namespace
}  // namespace pickplan::geometry
