// Tests for bounding.hpp (AABB, PCA OBB, convex hull) and sampling.hpp (surface samples).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/bounding.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/sampling.hpp"

namespace pickplan::geometry {
namespace {

/// Enclosed volume by the divergence theorem (positive for outward-oriented closed meshes).
double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (std::size_t f = 0; f < m.num_triangles(); ++f) {
    v += m.corner(f, 0).dot(m.corner(f, 1).cross(m.corner(f, 2)));
  }
  return v / 6.0;
}

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  q.normalize();
  return q.toRotationMatrix();
}

std::vector<Vec3> random_points(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Vec3> p;
  for (std::size_t i = 0; i < n; ++i) {
    p.emplace_back(rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.3));
  }
  return p;
}

/// Largest signed distance of any point to the plane of hull triangle f (> 0 = outside).
double max_outside(const TriangleMesh& hull, std::size_t f, const std::vector<Vec3>& pts) {
  const Vec3 n = hull.face_normal(f);
  const Vec3& a = hull.corner(f, 0);
  double worst = -std::numeric_limits<double>::infinity();
  for (const auto& p : pts) worst = std::max(worst, n.dot(p - a));
  return worst;
}

// ---------------------------------------------------------------------------------------------
// AABB

TEST(BoundingTest, AabbOfTranslatedBox) {
  const TriangleMesh box =
      make_box(Vec3(0.2, 0.4, 0.6), 2).transformed(Eigen::Matrix3d::Identity(), Vec3(1, 2, 3));
  const Aabb b = compute_aabb(box);
  EXPECT_TRUE(b.min.isApprox(Vec3(0.9, 1.8, 2.7), 1e-12));
  EXPECT_TRUE(b.max.isApprox(Vec3(1.1, 2.2, 3.3), 1e-12));
}

TEST(BoundingTest, AabbSkipsNonFiniteVertices) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const TriangleMesh m({{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {nan, 0, 0}, {0, inf, 5}},
                       {{0, 1, 2}, {0, 1, 3}});
  const Aabb b = compute_aabb(m);
  ASSERT_FALSE(b.empty());
  EXPECT_EQ(b.min, Vec3(0, 0, 0));
  EXPECT_EQ(b.max, Vec3(1, 2, 0));
  EXPECT_TRUE(compute_aabb(TriangleMesh()).empty());
}

// ---------------------------------------------------------------------------------------------
// Convex hull

TEST(ConvexHullTest, BoxHullHasEightVerticesTwelveTrianglesSameVolume) {
  // Subdivided faces add many coplanar points that must not become hull vertices.
  const TriangleMesh box = make_box(Vec3(0.3, 0.5, 0.7), 3);
  ASSERT_GT(box.num_vertices(), 8u);
  const TriangleMesh hull = convex_hull(box);
  EXPECT_EQ(hull.num_vertices(), 8u);
  EXPECT_EQ(hull.num_triangles(), 12u);
  EXPECT_NEAR(signed_volume(hull), 0.3 * 0.5 * 0.7, 1e-12);
  EXPECT_NEAR(signed_volume(hull), signed_volume(box), 1e-12);
  EXPECT_NEAR(hull.total_area(), box.total_area(), 1e-12);
  for (std::size_t f = 0; f < hull.num_triangles(); ++f) {
    EXPECT_GT(hull.face_area(f), 0) << "triangle " << f;
    // Outward: the normal points away from the centre (the origin).
    EXPECT_GT(hull.face_normal(f).dot(hull.face_centroid(f)), 0) << "triangle " << f;
  }
}

TEST(ConvexHullTest, IcosphereHullContainsAllVertices) {
  const TriangleMesh sphere = make_icosphere(0.25, 2);
  const TriangleMesh hull = convex_hull(sphere);
  // A strictly convex polyhedron is its own hull.
  EXPECT_EQ(hull.num_vertices(), sphere.num_vertices());
  EXPECT_EQ(hull.num_triangles(), 2 * hull.num_vertices() - 4);
  EXPECT_NEAR(signed_volume(hull), signed_volume(sphere), 1e-12);
  for (std::size_t f = 0; f < hull.num_triangles(); ++f) {
    EXPECT_LE(max_outside(hull, f, sphere.vertices()), 1e-12) << "triangle " << f;
  }
}

TEST(ConvexHullTest, RandomPointsMatchBruteForce) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const std::vector<Vec3> pts = random_points(40, seed);
    const TriangleMesh hull = convex_hull(pts);

    // Brute force: a triple is a hull face when every other point is on one side of its plane.
    std::set<std::size_t> bf_vertices;
    std::size_t bf_faces = 0;
    double bf_volume = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      for (std::size_t j = i + 1; j < pts.size(); ++j) {
        for (std::size_t k = j + 1; k < pts.size(); ++k) {
          const Vec3 n = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
          int pos = 0, neg = 0;
          for (std::size_t l = 0; l < pts.size(); ++l) {
            if (l == i || l == j || l == k) continue;
            const double d = n.dot(pts[l] - pts[i]);
            (d > 0 ? pos : neg)++;
          }
          if (pos != 0 && neg != 0) continue;
          ++bf_faces;
          bf_vertices.insert({i, j, k});
          // Orient outward (others on the negative side) and add to the volume.
          const double vol = pts[i].dot(pts[j].cross(pts[k])) / 6.0;
          bf_volume += pos == 0 ? vol : -vol;
        }
      }
    }
    EXPECT_EQ(hull.num_triangles(), bf_faces) << "seed " << seed;
    EXPECT_EQ(hull.num_vertices(), bf_vertices.size()) << "seed " << seed;
    for (const auto& v : hull.vertices()) {
      const auto it = std::find(pts.begin(), pts.end(), v);
      ASSERT_NE(it, pts.end());
      EXPECT_EQ(bf_vertices.count(static_cast<std::size_t>(it - pts.begin())), 1u);
    }
    EXPECT_NEAR(signed_volume(hull), bf_volume, 1e-12) << "seed " << seed;
    EXPECT_GT(signed_volume(hull), 0);
    // Every point is on or inside every face plane.
    for (std::size_t f = 0; f < hull.num_triangles(); ++f) {
      EXPECT_LE(max_outside(hull, f, pts), 1e-12) << "seed " << seed << " triangle " << f;
    }
  }
}

TEST(ConvexHullTest, ManyRandomPointsAreInside) {
  const std::vector<Vec3> pts = random_points(5000, 99);
  const TriangleMesh hull = convex_hull(pts);
  EXPECT_LT(hull.num_vertices(), pts.size());
  EXPECT_GT(signed_volume(hull), 0);
  EXPECT_EQ(hull.num_triangles(), 2 * hull.num_vertices() - 4);
  for (std::size_t f = 0; f < hull.num_triangles(); ++f) {
    EXPECT_LE(max_outside(hull, f, pts), 1e-12) << "triangle " << f;
  }
}

TEST(ConvexHullTest, CoplanarInputThrows) {
  std::vector<Vec3> plane;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) plane.emplace_back(0.1 * i, 0.07 * j, 0.0);
  }
  Rng rng(5);
  const Eigen::Matrix3d R = random_rotation(rng);
  std::vector<Vec3> tilted;
  for (const auto& p : plane) tilted.push_back(R * p + Vec3(0.3, -0.2, 1.0));
  std::vector<Vec3> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(0.1 * i, 0.2 * i, -0.3 * i);

  testing::internal::CaptureStdout();
  EXPECT_THROW(convex_hull(plane), InputError);
  EXPECT_THROW(convex_hull(tilted), InputError);
  EXPECT_THROW(convex_hull(line), InputError);
  // Qhull's diagnostics must not reach stdout.
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");

  try {
    convex_hull(plane);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("coplanar"), std::string::npos) << e.what();
  }
  // A flat mesh (a single quad).
  const TriangleMesh quad({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
  EXPECT_THROW(convex_hull(quad), InputError);
}

TEST(ConvexHullTest, TooFewOrNonFinitePointsThrow) {
  const std::vector<Vec3> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(convex_hull(three), InputError);
  EXPECT_THROW(convex_hull(std::vector<Vec3>{}), InputError);
  std::vector<Vec3> pts = random_points(10, 4);
  pts[3].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(convex_hull(pts), InputError);
  pts[3].y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(convex_hull(pts), InputError);
  // All points coincident.
  EXPECT_THROW(convex_hull(std::vector<Vec3>(6, Vec3(1, 2, 3))), InputError);
}

TEST(ConvexHullTest, RepeatedCallsAfterErrorsStillWork) {
  // Exercises the cleanup path: an error must not poison later calls (and ASan checks leaks).
  for (int i = 0; i < 20; ++i) {
    EXPECT_THROW(convex_hull(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}),
                 InputError);
    EXPECT_EQ(convex_hull(make_box(Vec3(1, 1, 1))).num_vertices(), 8u);
  }
}

TEST(ConvexHullTest, MeshOverloadIgnoresUnreferencedVertices) {
  const TriangleMesh box = make_box(Vec3(1, 1, 1));
  std::vector<Vec3> v = box.vertices();
  v.emplace_back(10, 10, 10);                                      // unreferenced, far away
  v.emplace_back(std::numeric_limits<double>::quiet_NaN(), 0, 0);  // unreferenced, not finite
  const TriangleMesh m(std::move(v), box.triangles());
  const TriangleMesh hull = convex_hull(m);
  EXPECT_EQ(hull.num_vertices(), 8u);
  EXPECT_NEAR(signed_volume(hull), 1.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// OBB

TEST(ObbTest, RotatedBoxRecoversExtentsAndVolume) {
  const Vec3 size(0.4, 0.25, 0.1);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rng rng(seed);
    const Eigen::Matrix3d R = random_rotation(rng);
    const Vec3 t(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const TriangleMesh mesh = make_box(size, 3).transformed(R, t);
    const Obb obb = compute_pca_obb(mesh);
    EXPECT_NEAR(obb.half_extents[0], 0.2, 1e-9) << "seed " << seed;
    EXPECT_NEAR(obb.half_extents[1], 0.125, 1e-9) << "seed " << seed;
    EXPECT_NEAR(obb.half_extents[2], 0.05, 1e-9) << "seed " << seed;
    EXPECT_NEAR(obb.volume(), size.prod(), 1e-9) << "seed " << seed;
    EXPECT_LT((obb.center - t).norm(), 1e-9) << "seed " << seed;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(std::abs(obb.axes.col(i).dot(R.col(i))), 1.0, 1e-9) << "seed " << seed;
    }
    EXPECT_NEAR(obb.axes.determinant(), 1.0, 1e-12);
    EXPECT_TRUE((obb.axes.transpose() * obb.axes).isIdentity(1e-12));
    // Every vertex inside the box.
    for (const auto& p : mesh.vertices()) {
      const Vec3 q = obb.axes.transpose() * (p - obb.center);
      EXPECT_TRUE((q.cwiseAbs().array() <= obb.half_extents.array() + 1e-12).all());
    }
  }
}

TEST(ObbTest, VertexDensityDoesNotBiasAxes) {
  // The same box with very different tessellation must give the same OBB.
  Rng rng(11);
  const Eigen::Matrix3d R = random_rotation(rng);
  const Vec3 size(0.3, 0.2, 0.15);
  const Obb coarse = compute_pca_obb(make_box(size, 1).transformed(R, Vec3::Zero()));
  const Obb fine = compute_pca_obb(make_box(size, 12).transformed(R, Vec3::Zero()));
  EXPECT_LT((coarse.half_extents - fine.half_extents).norm(), 1e-9);
  EXPECT_LT((coarse.half_extents - 0.5 * size).norm(), 1e-9);
  EXPECT_LT((fine.half_extents - 0.5 * size).norm(), 1e-9);

  // Many extra vertices crowded along one diagonal of the top face: they would tilt a
  // vertex-based PCA towards that diagonal, but leave the hull surface unchanged.
  const TriangleMesh box = make_box(size, 1);
  std::vector<Vec3> v = box.vertices();
  for (int i = 0; i <= 400; ++i) {
    const double s = -1.0 + 2.0 * i / 400.0;
    v.emplace_back(0.5 * s * size.x(), 0.5 * s * size.y(), 0.5 * size.z());
  }
  const Obb crowded =
      compute_pca_obb(TriangleMesh(std::move(v), box.triangles()).transformed(R, Vec3::Zero()));
  EXPECT_LT((crowded.half_extents - 0.5 * size).norm(), 1e-9);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::abs(crowded.axes.col(i).dot(R.col(i))), 1.0, 1e-9) << i;
  }
}

TEST(ObbTest, FlatMeshFallsBackToItsOwnTriangles) {
  Rng rng(3);
  const Eigen::Matrix3d R = random_rotation(rng);
  const TriangleMesh quad =
      TriangleMesh({{-0.2, -0.05, 0}, {0.2, -0.05, 0}, {0.2, 0.05, 0}, {-0.2, 0.05, 0}},
                   {{0, 1, 2}, {0, 2, 3}})
          .transformed(R, Vec3(1, 0, 0));
  const Obb obb = compute_pca_obb(quad);
  EXPECT_NEAR(obb.half_extents[0], 0.2, 1e-9);
  EXPECT_NEAR(obb.half_extents[1], 0.05, 1e-9);
  EXPECT_NEAR(obb.half_extents[2], 0.0, 1e-9);
  EXPECT_NEAR(std::abs(obb.axes.col(2).dot(R.col(2))), 1.0, 1e-9);
  EXPECT_LT((obb.center - Vec3(1, 0, 0)).norm(), 1e-9);
}

TEST(ObbTest, EmptyMeshThrows) {
  EXPECT_THROW(compute_pca_obb(TriangleMesh()), InputError);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(compute_pca_obb(TriangleMesh({{nan, 0, 0}}, {})), InputError);
}

// ---------------------------------------------------------------------------------------------
// Uniform surface sampling

/// Barycentric coordinates of p in triangle f and its distance from the triangle's plane.
std::pair<Vec3, double> barycentric(const TriangleMesh& m, std::size_t f, const Vec3& p) {
  const Vec3& a = m.corner(f, 0);
  const Vec3 e1 = m.corner(f, 1) - a, e2 = m.corner(f, 2) - a, d = p - a;
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
  const double b1 = d.dot(e1), b2 = d.dot(e2);
  const double den = d11 * d22 - d12 * d12;
  const double v = (d22 * b1 - d12 * b2) / den;
  const double w = (d11 * b2 - d12 * b1) / den;
  return {Vec3(1 - v - w, v, w), std::abs(m.face_normal(f).dot(d))};
}

TEST(SamplingTest, SamplesLieOnTheirTriangles) {
  const TriangleMesh mesh =
      make_icosphere(0.1, 2).transformed(Eigen::Matrix3d::Identity(), Vec3(0.5, -0.3, 0.2));
  const auto samples = sample_surface(mesh, 5000, 42);
  ASSERT_EQ(samples.size(), 5000u);
  for (const auto& s : samples) {
    ASSERT_LT(s.triangle, mesh.num_triangles());
    const auto [bary, dist] = barycentric(mesh, s.triangle, s.point);
    EXPECT_LT(dist, 1e-12);
    EXPECT_GE(bary.minCoeff(), -1e-12);
    EXPECT_EQ(s.normal, mesh.face_normal(s.triangle));
  }
  EXPECT_TRUE(sample_surface(mesh, 0, 1).empty());
}

TEST(SamplingTest, FaceCountsAreProportionalToArea) {
  // Box faces have areas 6, 3 and 2 (x, y, z pairs): total 22.
  const TriangleMesh box = make_box(Vec3(1, 2, 3));
  const std::size_t n = 220000;
  const auto samples = sample_surface(box, n, 7);
  std::vector<double> count(box.num_triangles(), 0);
  for (const auto& s : samples) count[s.triangle] += 1;
  double chi2 = 0;
  for (std::size_t f = 0; f < box.num_triangles(); ++f) {
    const double p = box.face_area(f) / box.total_area();
    const double expected = p * static_cast<double>(n);
    const double sigma = std::sqrt(expected * (1 - p));
    EXPECT_LT(std::abs(count[f] - expected), 5 * sigma)
        << "triangle " << f << " area " << box.face_area(f);
    chi2 += (count[f] - expected) * (count[f] - expected) / expected;
  }
  // 11 degrees of freedom: P(chi2 > 40) < 1e-4.
  EXPECT_LT(chi2, 40.0);
}

TEST(SamplingTest, UniformInsideATriangle) {
  const TriangleMesh tri({{0, 0, 0}, {2, 0, 0}, {0.3, 1, 0.5}}, {{0, 1, 2}});
  const std::size_t n = 100000;
  const auto samples = sample_surface(tri, n, 3);
  Vec3 mean = Vec3::Zero();
  double near_a = 0;  // fraction with barycentric a > 1/2: a sub-triangle of 1/4 of the area
  for (const auto& s : samples) {
    const Vec3 b = barycentric(tri, 0, s.point).first;
    mean += b;
    if (b[0] > 0.5) near_a += 1;
  }
  mean /= static_cast<double>(n);
  near_a /= static_cast<double>(n);
  const double sigma_mean = std::sqrt(1.0 / 18.0 / static_cast<double>(n));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mean[k], 1.0 / 3.0, 5 * sigma_mean) << k;
  EXPECT_NEAR(near_a, 0.25, 5 * std::sqrt(0.25 * 0.75 / static_cast<double>(n)));
}

TEST(SamplingTest, SameSeedSameSamplesDifferentSeedDifferent) {
  const TriangleMesh mesh = make_torus(0.1, 0.03, 24, 12);
  const auto a = sample_surface(mesh, 1000, 123);
  const auto b = sample_surface(mesh, 1000, 123);
  const auto c = sample_surface(mesh, 1000, 124);
  ASSERT_EQ(a.size(), b.size());
  bool all_same = true, any_diff = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    all_same = all_same && a[i].point == b[i].point && a[i].triangle == b[i].triangle;
    any_diff = any_diff || a[i].point != c[i].point;
  }
  EXPECT_TRUE(all_same);
  EXPECT_TRUE(any_diff);
}

TEST(SamplingTest, ZeroAreaMeshThrows) {
  EXPECT_THROW(sample_surface(TriangleMesh(), 10, 1), InputError);
  const TriangleMesh degenerate({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}, {0, 0, 1}});
  EXPECT_THROW(sample_surface(degenerate, 10, 1), InputError);
  PoissonDiskSettings s;
  s.radius = 0.1;
  EXPECT_THROW(sample_poisson_disk(degenerate, s), InputError);
}

TEST(SamplingTest, DegenerateTrianglesAreNeverPicked) {
  const TriangleMesh m({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}},
                       {{0, 1, 3}, {0, 1, 2}, {1, 1, 3}});
  for (const auto& s : sample_surface(m, 2000, 9)) EXPECT_EQ(s.triangle, 1u);
}

// ---------------------------------------------------------------------------------------------
// Poisson-disk sampling

double min_pair_distance(const std::vector<SurfaceSample>& s) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      best = std::min(best, (s[i].point - s[j].point).norm());
    }
  }
  return best;
}

TEST(SamplingPoissonTest, MinimumDistanceAndCoverageWithRadius) {
  const TriangleMesh sphere = make_icosphere(0.1, 3);
  PoissonDiskSettings settings;
  settings.radius = 0.012;
  settings.seed = 5;
  const auto samples = sample_poisson_disk(sphere, settings);
  const double r = settings.radius;
  EXPECT_GE(min_pair_distance(samples), r);
  // Between about 0.45 A/r^2 and the hexagonal-packing bound 2 A / (sqrt(3) r^2).
  const double a_over_r2 = sphere.total_area() / (r * r);
  EXPECT_GE(static_cast<double>(samples.size()), 0.45 * a_over_r2);
  EXPECT_LE(static_cast<double>(samples.size()), 1.2 * a_over_r2);
  // No large holes: every surface point is within 2 r of a sample.
  for (const auto& probe : sample_surface(sphere, 2000, 77)) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& s : samples) nearest = std::min(nearest, (s.point - probe.point).norm());
    EXPECT_LT(nearest, 2 * r);
  }
  // Samples lie on their triangles.
  for (const auto& s : samples) {
    const auto [bary, dist] = barycentric(sphere, s.triangle, s.point);
    EXPECT_LT(dist, 1e-12);
    EXPECT_GE(bary.minCoeff(), -1e-12);
  }
}

TEST(SamplingPoissonTest, TargetCountDerivesRadius) {
  const TriangleMesh box = make_box(Vec3(0.3, 0.2, 0.1));
  PoissonDiskSettings settings;
  settings.target_count = 600;
  settings.seed = 8;
  const auto samples = sample_poisson_disk(box, settings);
  const double r = poisson_disk_radius_for_count(box.total_area(), 600);
  EXPECT_LE(samples.size(), 600u);
  EXPECT_GE(samples.size(), 540u);
  EXPECT_GE(min_pair_distance(samples), r);
  // Area-weighted: the two large faces (z) hold about 0.06/0.22 of the samples each.
  std::size_t on_z = 0;
  for (const auto& s : samples) on_z += std::abs(s.normal.z()) > 0.5 ? 1 : 0;
  const double frac_z = static_cast<double>(on_z) / static_cast<double>(samples.size());
  EXPECT_NEAR(frac_z, 2 * 0.06 / 0.22, 0.08);
}

TEST(SamplingPoissonTest, RadiusWithTargetCapsTheOutput) {
  const TriangleMesh sphere = make_icosphere(0.1, 3);
  PoissonDiskSettings settings;
  settings.radius = 0.01;
  settings.target_count = 50;
  const auto samples = sample_poisson_disk(sphere, settings);
  EXPECT_EQ(samples.size(), 50u);
  EXPECT_GE(min_pair_distance(samples), 0.01);
}

TEST(SamplingPoissonTest, Deterministic) {
  const TriangleMesh torus = make_torus(0.1, 0.03, 24, 12);
  PoissonDiskSettings settings;
  settings.radius = 0.01;
  settings.seed = 21;
  const auto a = sample_poisson_disk(torus, settings);
  const auto b = sample_poisson_disk(torus, settings);
  settings.seed = 22;
  const auto c = sample_poisson_disk(torus, settings);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].point, b[i].point);
    EXPECT_EQ(a[i].triangle, b[i].triangle);
  }
  bool any_diff = a.size() != c.size();
  for (std::size_t i = 0; !any_diff && i < a.size(); ++i) any_diff = a[i].point != c[i].point;
  EXPECT_TRUE(any_diff);
}

TEST(SamplingPoissonTest, BadSettingsThrow) {
  const TriangleMesh box = make_box(Vec3(1, 1, 1));
  PoissonDiskSettings s;
  EXPECT_THROW(sample_poisson_disk(box, s), InputError);  // radius and target both 0
  s.radius = -0.1;
  EXPECT_THROW(sample_poisson_disk(box, s), InputError);
  s.radius = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(sample_poisson_disk(box, s), InputError);
  s.radius = 0.1;
  s.oversampling = 0.5;
  EXPECT_THROW(sample_poisson_disk(box, s), InputError);
  s.oversampling = 8;
  s.radius = 1e-9;  // pool far beyond the limit
  EXPECT_THROW(sample_poisson_disk(box, s), InputError);
  EXPECT_THROW(poisson_disk_radius_for_count(0.0, 10), InputError);
  EXPECT_THROW(poisson_disk_radius_for_count(1.0, 0), InputError);
}

}  // namespace
}  // namespace pickplan::geometry
