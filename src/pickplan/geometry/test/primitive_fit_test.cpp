// Primitive fits and decomposition: analytic shapes fitted as one primitive of the right kind
// (dimensions within 2 %, the right axis), compound shapes split into their parts, determinism,
// bad input.
#include "pickplan/geometry/primitive_fit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"

namespace pickplan::geometry {
namespace {

const Eigen::Matrix3d kTurn =
    Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
const Vec3 kShift(0.11, -0.05, 0.32);

TriangleMesh merge(const TriangleMesh& a, const TriangleMesh& b) {
  auto v = a.vertices();
  auto t = a.triangles();
  const auto off = static_cast<std::uint32_t>(v.size());
  v.insert(v.end(), b.vertices().begin(), b.vertices().end());
  for (auto tri : b.triangles()) t.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
  return TriangleMesh(std::move(v), std::move(t));
}

// Frustum along z (radius r0 at -h/2, r1 at +h/2), closed with caps, outward wound.
TriangleMesh make_frustum(double r0, double r1, double h, int seg) {
  std::vector<Vec3> v;
  std::vector<Tri> t;
  for (int i = 0; i < seg; ++i) {
    const double a = 2 * M_PI * i / seg;
    v.emplace_back(r0 * std::cos(a), r0 * std::sin(a), -h / 2);
    v.emplace_back(r1 * std::cos(a), r1 * std::sin(a), h / 2);
  }
  const auto c0 = static_cast<std::uint32_t>(v.size());
  v.emplace_back(0, 0, -h / 2);
  v.emplace_back(0, 0, h / 2);
  for (int i = 0; i < seg; ++i) {
    const auto b0 = static_cast<std::uint32_t>(2 * i), t0 = b0 + 1;
    const auto b1 = static_cast<std::uint32_t>(2 * ((i + 1) % seg)), t1 = b1 + 1;
    t.push_back({b0, b1, t1});
    t.push_back({b0, t1, t0});
    t.push_back({c0, b1, b0});
    t.push_back({c0 + 1, t0, t1});
  }
  return TriangleMesh(std::move(v), std::move(t));
}

PrimitiveDecomposition decompose(const TriangleMesh& m, std::uint64_t seed = 1) {
  return decompose_into_primitives(m, PrimitiveFitSettings{}, seed);
}

Vec3 sorted(Vec3 v) {
  std::sort(v.data(), v.data() + 3);
  return v;
}

TEST(PrimitiveFit, BoxIsOneBoxWithItsSizeAndAxes) {
  const Vec3 size(0.04, 0.06, 0.1);
  const auto d = decompose(make_box(size, 2).transformed(kTurn, kShift));
  ASSERT_EQ(d.primitives.size(), 1u);
  const auto& p = d.primitives[0];
  EXPECT_EQ(p.kind, PrimitiveKind::kBox);
  const Vec3 got = sorted(p.size);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], size[k], 0.02 * size[k]) << k;
  EXPECT_LT((p.center - kShift).norm(), 0.02 * size.minCoeff());
  // The axis along the longest side is the turned z axis.
  int longest = 0;
  p.size.maxCoeff(&longest);
  EXPECT_GT(std::abs(p.axes.col(longest).dot(kTurn.col(2))), std::cos(2.0 * M_PI / 180));
  EXPECT_LT(p.fit_error, 0.01);
  EXPECT_NEAR(p.area, 2 * (0.04 * 0.06 + 0.04 * 0.1 + 0.06 * 0.1), 1e-9);
  EXPECT_NEAR(p.axes.determinant(), 1.0, 1e-9);
  for (double c : p.cover) EXPECT_GT(c, 0.75);  // every face is there (sampling noise ±10 %)
}

TEST(PrimitiveFit, CylindersTallAndSquatAreCylinders) {
  for (const auto& [r, h] : {std::pair{0.03, 0.12}, std::pair{0.05, 0.03}}) {
    const auto d = decompose(make_cylinder(r, h, 64).transformed(kTurn, kShift));
    ASSERT_EQ(d.primitives.size(), 1u) << r << " " << h;
    const auto& p = d.primitives[0];
    EXPECT_EQ(p.kind, PrimitiveKind::kCylinder) << to_string(p.kind);
    EXPECT_NEAR(p.size.x(), r, 0.02 * r);
    EXPECT_NEAR(p.size.z(), h, 0.02 * h);
    EXPECT_GT(std::abs(p.axis().dot(kTurn.col(2))), std::cos(2.0 * M_PI / 180));
    EXPECT_LT((p.center - kShift).norm(), 0.02 * std::min(r, h));
  }
}

TEST(PrimitiveFit, SphereIsASphere) {
  const double r = 0.04;
  const auto d = decompose(make_icosphere(r, 3).transformed(kTurn, kShift));
  ASSERT_EQ(d.primitives.size(), 1u);
  EXPECT_EQ(d.primitives[0].kind, PrimitiveKind::kSphere);
  EXPECT_NEAR(d.primitives[0].size.x(), r, 0.02 * r);
  EXPECT_LT((d.primitives[0].center - kShift).norm(), 0.02 * r);
}

TEST(PrimitiveFit, FrustumIsACone) {
  const double r0 = 0.05, r1 = 0.02, h = 0.1;
  const auto d = decompose(make_frustum(r0, r1, h, 64).transformed(kTurn, kShift));
  ASSERT_EQ(d.primitives.size(), 1u);
  const auto& p = d.primitives[0];
  ASSERT_EQ(p.kind, PrimitiveKind::kCone) << to_string(p.kind);
  // The axis may point either way: radii swap with it.
  const bool up = p.axis().dot(kTurn.col(2)) > 0;
  EXPECT_GT(std::abs(p.axis().dot(kTurn.col(2))), std::cos(2.0 * M_PI / 180));
  EXPECT_NEAR(up ? p.size.x() : p.size.y(), r0, 0.02 * r0);
  EXPECT_NEAR(up ? p.size.y() : p.size.x(), r1, 0.02 * r0);
  EXPECT_NEAR(p.size.z(), h, 0.02 * h);
}

TEST(PrimitiveFit, DumbbellSplitsIntoCylinderAndSphere) {
  // A bar (cylinder r 1.2 cm, 10 cm long) with a ball (r 3 cm) touching its top end.
  const double rc = 0.012, hc = 0.1, rs = 0.03;
  const auto mesh = merge(
      make_cylinder(rc, hc, 48),
      make_icosphere(rs, 3).transformed(Eigen::Matrix3d::Identity(), Vec3(0, 0, hc / 2 + rs)));
  const auto d = decompose(mesh.transformed(kTurn, kShift));
  ASSERT_EQ(d.primitives.size(), 2u);
  EXPECT_EQ(d.splits, 1);
  // Largest area first: the ball (4π·9 cm² > 2π·1.2·10 cm²).
  EXPECT_EQ(d.primitives[0].kind, PrimitiveKind::kSphere) << to_string(d.primitives[0].kind);
  EXPECT_EQ(d.primitives[1].kind, PrimitiveKind::kCylinder) << to_string(d.primitives[1].kind);
  EXPECT_NEAR(d.primitives[0].size.x(), rs, 0.02 * rs);
  EXPECT_NEAR(d.primitives[1].size.x(), rc, 0.02 * rc);
  EXPECT_NEAR(d.primitives[1].size.z(), hc, 0.02 * hc);
  EXPECT_GT(std::abs(d.primitives[1].axis().dot(kTurn.col(2))), std::cos(2.0 * M_PI / 180));
}

TEST(PrimitiveFit, LShapeSplitsIntoTwoBoxes) {
  // L outline: a 10 × 2 cm foot and a 2 × 8 cm leg, 3 cm thick.
  const std::vector<Eigen::Vector2d> outline = {{0, 0},       {0.1, 0},     {0.1, 0.02},
                                                {0.02, 0.02}, {0.02, 0.08}, {0, 0.08}};
  const auto d = decompose(make_prism(outline, 0.03).transformed(kTurn, kShift));
  ASSERT_EQ(d.primitives.size(), 2u);
  for (const auto& p : d.primitives) {
    EXPECT_EQ(p.kind, PrimitiveKind::kBox) << to_string(p.kind);
    EXPECT_LT(p.fit_error, 0.02);
  }
  // The two boxes: 10 × 2 or 8 × 2 (cut at x = 2 cm) or 10 × 2 and 2 × 6 (cut at y = 2 cm).
  const Vec3 a = sorted(d.primitives[0].size), b = sorted(d.primitives[1].size);
  EXPECT_NEAR(a[0], 0.02, 0.001);
  EXPECT_NEAR(b[0], 0.02, 0.001);
  EXPECT_NEAR(a[1], 0.03, 0.001);
  EXPECT_NEAR(b[1], 0.03, 0.001);
  EXPECT_NEAR(a[2] + b[2], 0.16, 0.004);
  // The cut leaves one face of a part uncovered; the other faces are (mostly) there.
  double least = 1;
  for (const auto& p : d.primitives) {
    int covered = 0;
    for (double c : p.cover) covered += c > 0.5, least = std::min(least, c);
    EXPECT_GE(covered, 5);
  }
  EXPECT_LT(least, 0.1);
}

TEST(PrimitiveFit, SameSeedSameDecomposition) {
  const std::vector<Eigen::Vector2d> outline = {{0, 0},       {0.1, 0},     {0.1, 0.02},
                                                {0.02, 0.02}, {0.02, 0.08}, {0, 0.08}};
  const auto mesh = make_prism(outline, 0.03);
  const auto a = decompose(mesh, 5), b = decompose(mesh, 5), c = decompose(mesh, 6);
  ASSERT_EQ(a.primitives.size(), b.primitives.size());
  for (std::size_t i = 0; i < a.primitives.size(); ++i) {
    EXPECT_EQ(a.primitives[i].center, b.primitives[i].center);
    EXPECT_EQ(a.primitives[i].size, b.primitives[i].size);
    EXPECT_EQ(a.primitives[i].axes, b.primitives[i].axes);
    EXPECT_EQ(a.primitives[i].fit_error, b.primitives[i].fit_error);
  }
  ASSERT_FALSE(c.primitives.empty());
  EXPECT_NE(a.primitives[0].fit_error, c.primitives[0].fit_error);  // another sample
}

TEST(PrimitiveFit, LimitsAndDeadline) {
  const auto mesh = make_torus(0.04, 0.01, 48, 16);  // no primitive fits a ring well
  PrimitiveFitSettings s;
  s.max_primitives = 3;
  EXPECT_LE(decompose_into_primitives(mesh, s, 1).primitives.size(), 3u);
  s.max_primitives = 8;
  s.max_depth = 0;
  EXPECT_EQ(decompose_into_primitives(mesh, s, 1).primitives.size(), 1u);
  s.max_depth = 3;
  s.min_part_size = 0.11;  // no child may be smaller than 11 cm: the ring is 10 cm across
  EXPECT_EQ(decompose_into_primitives(mesh, s, 1).primitives.size(), 1u);
  s.min_part_size = 0;
  const auto d = decompose_into_primitives(mesh, s, 1, Deadline(1e-9));
  EXPECT_FALSE(d.complete);
  EXPECT_EQ(d.primitives.size(), 1u);  // the whole-object fit is always there
}

TEST(PrimitiveFit, BadInput) {
  EXPECT_THROW(decompose_into_primitives(TriangleMesh(), {}, 1), InputError);
  const TriangleMesh flat({Vec3::Zero(), Vec3::Zero(), Vec3::Zero()}, {Tri{0, 1, 2}});
  EXPECT_THROW(decompose_into_primitives(flat, {}, 1), InputError);
  PrimitiveFitSettings s;
  s.samples = 3;
  EXPECT_THROW(decompose_into_primitives(make_box(Vec3::Ones()), s, 1), InputError);
  s = {};
  s.max_error = std::nan("");
  EXPECT_THROW(decompose_into_primitives(make_box(Vec3::Ones()), s, 1), InputError);
  // Too few samples for a fit: an infinite error, never a crash.
  EXPECT_FALSE(std::isfinite(fit_sphere({}).fit_error));
  EXPECT_FALSE(std::isfinite(fit_cylinder({}).fit_error));
}

}  // namespace
}  // namespace pickplan::geometry
