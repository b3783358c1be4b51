// Ray casting (RayCaster) and proximity queries (MeshBvh) checked against analytic answers,
// brute force and each other.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/raycaster.hpp"

namespace pickplan::geometry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double n = v.norm();
    if (n > 1e-3 && n <= 1) return v / n;
  }
}

Vec3 random_in_box(Rng& rng, const Aabb& b, double margin) {
  const Vec3 lo = b.min - Vec3::Constant(margin);
  const Vec3 hi = b.max + Vec3::Constant(margin);
  return Vec3(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()),
              rng.uniform(lo.z(), hi.z()));
}

// Exact signed distance of a box of half extents h centred at the origin.
double box_sdf(const Vec3& p, const Vec3& h) {
  const Vec3 q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// Reads the v/f lines of an OBJ (enough for the YCB meshes); empty mesh when missing.
TriangleMesh read_obj_or_empty(const std::string& path) {
  std::ifstream in(path);
  if (!in) return {};
  std::vector<Vec3> v;
  std::vector<Tri> t;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      double x, y, z;
      ls >> x >> y >> z;
      v.emplace_back(x, y, z);
    } else if (tag == "f") {
      std::vector<std::uint32_t> idx;
      std::string tok;
      while (ls >> tok) {
        const long i = std::stol(tok.substr(0, tok.find('/')));
        idx.push_back(static_cast<std::uint32_t>(i > 0 ? i - 1 : static_cast<long>(v.size()) + i));
      }
      for (std::size_t k = 2; k < idx.size(); ++k) t.push_back({idx[0], idx[k - 1], idx[k]});
    }
  }
  return TriangleMesh(std::move(v), std::move(t));
}

// ---------------------------------------------------------------------------------------------
// RayCaster

TEST(RayCasterTest, BoxAxisRayHasDoublePrecisionDistance) {
  const Vec3 size(1.0, 0.8, 0.6);
  const TriangleMesh box = make_box(size);
  const RayCaster rc(box);
  EXPECT_EQ(rc.num_triangles(), 12u);
  EXPECT_EQ(rc.num_skipped(), 0u);
  EXPECT_GE(rc.build_seconds(), 0.0);

  // An origin whose coordinates float cannot represent: float-only t would be off by ~1e-7.
  const double z0 = 5.123456789012345;
  Ray ray{Vec3(0.123456789, -0.0987654321, z0), Vec3(0, 0, -1)};
  RayHit h = rc.intersect(ray);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, z0 - 0.3, 1e-13);
  EXPECT_NEAR(h.point.z(), 0.3, 1e-13);
  EXPECT_NEAR(h.point.x(), 0.123456789, 1e-15);
  EXPECT_LT((h.normal - Vec3(0, 0, 1)).norm(), 1e-15);
  EXPECT_LT((box.face_normal(h.triangle) - Vec3(0, 0, 1)).norm(), 1e-15);
  // Barycentrics (Embree's, float precision) reproduce the point.
  const Vec3 q = (1 - h.u - h.v) * box.corner(h.triangle, 0) + h.u * box.corner(h.triangle, 1) +
                 h.v * box.corner(h.triangle, 2);
  EXPECT_LT((q - h.point).norm(), 1e-6);

  // A non-unit direction measures t in multiples of |dir|.
  ray.dir = Vec3(0, 0, -2);
  h = rc.intersect(ray);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 0.5 * (z0 - 0.3), 1e-13);

  // From inside, the far wall is hit from behind; the normal is still the outward face normal.
  h = rc.intersect(Ray{Vec3(0.1, 0.1, 0.1), Vec3(1, 0, 0)});
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 0.4, 1e-14);
  EXPECT_LT((h.normal - Vec3(1, 0, 0)).norm(), 1e-15);

  // Pointing away: miss.
  h = rc.intersect(Ray{Vec3(0, 0, 2), Vec3(0, 0, 1)});
  EXPECT_FALSE(h.hit);
  EXPECT_EQ(h.triangle, RayHit::kNoTriangle);
}

TEST(RayCasterTest, IcosphereRadialRaysHitThePolyhedron) {
  const double r = 0.25;
  const TriangleMesh s = make_icosphere(r, 4);
  const RayCaster rc(s);
  Rng rng(7);
  for (int i = 0; i < 500; ++i) {
    const Vec3 u = random_unit(rng);
    const Vec3 o = (3.0 + 10 * rng.uniform()) * u;
    const RayHit h = rc.intersect(Ray{o, -u});
    ASSERT_TRUE(h.hit) << i;
    // Inscribed polyhedron: the hit lies between the inner radius and the sphere, on the ray
    // towards the centre, and on the hit triangle's plane.
    EXPECT_LE(h.point.norm(), r * (1 + 1e-14));
    EXPECT_GE(h.point.norm(), r * 0.99);
    EXPECT_NEAR(h.t, o.norm() - h.point.norm(), 1e-13);
    EXPECT_NEAR((h.point - s.corner(h.triangle, 0)).dot(s.face_normal(h.triangle)), 0.0, 1e-14);
    EXPECT_GT(h.normal.dot(u), 0.99);  // outward, nearly radial
    EXPECT_GE(h.u, 0.0);
    EXPECT_GE(h.v, 0.0);
    EXPECT_LE(h.u + h.v, 1.0);
  }
}

TEST(RayCasterTest, CylinderCapAndSeamEdge) {
  const double r = 0.04, height = 0.2;
  const TriangleMesh c = make_cylinder(r, height, 32);
  const RayCaster rc(c);
  RayHit h = rc.intersect(Ray{Vec3(0.011, -0.007, 3.0), Vec3(0, 0, -1)});
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 3.0 - 0.5 * height, 1e-14);
  EXPECT_LT((h.normal - Vec3(0, 0, 1)).norm(), 1e-12);
  // Exactly onto the vertical seam edge at angle 0 (shared by two side triangles): watertight.
  h = rc.intersect(Ray{Vec3(5.0, 0.0, 0.01), Vec3(-1, 0, 0)});
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 5.0 - r, 1e-14);
  EXPECT_EQ(rc.count_crossings(Ray{Vec3(5.0, 0.0, 0.01), Vec3(-1, 0, 0)}), 2);
  // Exactly along the axis through both cap centres (a vertex shared by 32 triangles).
  EXPECT_EQ(rc.count_crossings(Ray{Vec3(0, 0, 2.0), Vec3(0, 0, -1)}), 2);
}

TEST(RayCasterTest, TorusHoleCrossingsAndRange) {
  const double major = 0.1, minor = 0.03;
  const TriangleMesh t = make_torus(major, minor, 48, 24);
  const RayCaster rc(t);
  // Straight down through the hole: nothing.
  EXPECT_FALSE(rc.intersect(Ray{Vec3(0.001, 0.002, 1.0), Vec3(0, 0, -1)}).hit);
  EXPECT_EQ(rc.count_crossings(Ray{Vec3(0.001, 0.002, 1.0), Vec3(0, 0, -1)}), 0);
  // Along x through both sides of the ring: 4 crossings, 2 before the centre.
  const Ray across{Vec3(-1.0, 0.00456, 0.00123), Vec3(1, 0, 0)};
  EXPECT_EQ(rc.count_crossings(across), 4);
  Ray half = across;
  half.tmax = 1.0;
  EXPECT_EQ(rc.count_crossings(half), 2);
  // First hit on the outer wall, near x = -(major + minor).
  const RayHit h = rc.intersect(across);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point.x(), -(major + minor), 2e-3);
  EXPECT_LT(h.normal.x(), -0.9);
  // Starting inside the tube: an odd number of crossings in any direction.
  Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    EXPECT_EQ(rc.count_crossings(Ray{Vec3(major, 0.0, 0.0), random_unit(rng)}) % 2, 1) << i;
  }
}

TEST(RayCasterTest, RangeLimitsAndOcclusion) {
  const TriangleMesh box = make_box(Vec3(1, 1, 1));
  const RayCaster rc(box);
  Ray ray{Vec3(0, 0, 3), Vec3(0, 0, -1)};  // top face at t = 2.5, bottom at t = 3.5
  EXPECT_TRUE(rc.occluded(ray));
  ray.tmax = 2.4;
  EXPECT_FALSE(rc.intersect(ray).hit);
  EXPECT_FALSE(rc.occluded(ray));
  ray.tmax = 2.6;
  EXPECT_TRUE(rc.occluded(ray));
  EXPECT_NEAR(rc.intersect(ray).t, 2.5, 1e-15);
  ray.tmin = 2.6;
  ray.tmax = kInf;
  const RayHit h = rc.intersect(ray);  // skips the top face
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 3.5, 1e-15);
  EXPECT_LT((h.normal - Vec3(0, 0, -1)).norm(), 1e-15);
  EXPECT_EQ(rc.count_crossings(ray), 1);
  ray.tmin = 3.0;
  ray.tmax = 2.0;  // empty range
  EXPECT_FALSE(rc.intersect(ray).hit);
  EXPECT_FALSE(rc.occluded(ray));
  EXPECT_EQ(rc.count_crossings(ray), 0);
}

TEST(RayCasterTest, BatchEqualsSingleOnRandomRays) {
  std::vector<TriangleMesh> meshes;
  meshes.push_back(make_icosphere(0.3, 3));
  meshes.push_back(make_torus(0.2, 0.05));
  meshes.push_back(make_box(Vec3(0.3, 0.2, 0.1), 3));
  Rng rng(42);
  for (const TriangleMesh& m : meshes) {
    const RayCaster rc(m);
    EXPECT_TRUE(rc.packet_width() == 8 || rc.packet_width() == 16);
    std::vector<Ray> rays(1003);  // not a multiple of the packet width
    for (Ray& r : rays) {
      r.origin = random_in_box(rng, m.bounds(), 0.5);
      const Vec3 target = random_in_box(rng, m.bounds(), 0.05);
      r.dir = (target - r.origin) * rng.uniform(0.5, 3.0);
      if (rng.uniform() < 0.2) r.tmin = rng.uniform(0, 0.8);
      if (rng.uniform() < 0.2) r.tmax = rng.uniform(0.2, 1.2);
    }
    std::vector<RayHit> hits(rays.size());
    rc.intersect(rays, hits);
    int n_hit = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const RayHit s = rc.intersect(rays[i]);
      ASSERT_EQ(s.hit, hits[i].hit) << i;
      if (!s.hit) continue;
      ++n_hit;
      EXPECT_EQ(s.triangle, hits[i].triangle) << i;
      EXPECT_EQ(s.t, hits[i].t) << i;
      EXPECT_EQ(s.point, hits[i].point) << i;
      EXPECT_EQ(s.normal, hits[i].normal) << i;
      EXPECT_GE(s.t, rays[i].tmin);
      EXPECT_LE(s.t, rays[i].tmax);
    }
    EXPECT_GT(n_hit, 300);  // the test exercises hits, not just misses
    EXPECT_LT(n_hit, 1003);
  }
}

TEST(RayCasterTest, InvalidInputThrows) {
  const RayCaster rc(make_box(Vec3(1, 1, 1)));
  EXPECT_THROW(rc.intersect(Ray{Vec3(0, 0, 2), Vec3(0, 0, 0)}), InputError);
  EXPECT_THROW(rc.intersect(Ray{Vec3(kNaN, 0, 2), Vec3(0, 0, -1)}), InputError);
  EXPECT_THROW(rc.intersect(Ray{Vec3(0, 0, 2), Vec3(0, kInf, -1)}), InputError);
  EXPECT_THROW(rc.occluded(Ray{Vec3(0, 0, 2), Vec3(0, 0, -1), -1.0}), InputError);
  EXPECT_THROW(rc.count_crossings(Ray{Vec3(0, 0, 2), Vec3(0, 0, -1), 0.0, kNaN}), InputError);
  std::vector<Ray> rays(3, Ray{Vec3(0, 0, 2), Vec3(0, 0, -1)});
  std::vector<RayHit> hits(2);
  EXPECT_THROW(rc.intersect(rays, hits), InputError);
  hits.resize(3);
  rays[2].dir.setZero();
  EXPECT_THROW(rc.intersect(rays, hits), InputError);
}

// A box whose triangles come after junk ones: NaN corners, repeated indices, collinear corners.
TriangleMesh box_with_junk(std::size_t* junk_count) {
  const TriangleMesh box = make_box(Vec3(1, 1, 1));
  std::vector<Vec3> v = box.vertices();
  const auto n = static_cast<std::uint32_t>(v.size());
  v.emplace_back(kNaN, 0, 0);
  v.emplace_back(0, kInf, 0);
  v.emplace_back(-0.5, 0.0, 0.0);
  v.emplace_back(0.5, 0.0, 0.0);
  v.emplace_back(0.0, 0.0, 0.0);  // collinear with the two before
  std::vector<Tri> t = {{n, n + 2, n + 3},
                        {n + 1, n + 2, n + 3},
                        {n + 2, n + 2, n + 3},
                        {n + 2, n + 3, n + 4},
                        {0, 0, 1},
                        {n, n, n}};
  *junk_count = t.size();
  for (const Tri& f : box.triangles()) t.push_back(f);
  return TriangleMesh(std::move(v), std::move(t));
}

TEST(RayCasterTest, DegenerateAndNonFiniteTrianglesAreSkipped) {
  std::size_t junk = 0;
  const TriangleMesh m = box_with_junk(&junk);
  const TriangleMesh box = make_box(Vec3(1, 1, 1));
  const RayCaster rc(m);
  const RayCaster ref(box);
  EXPECT_EQ(rc.num_skipped(), junk);
  Rng rng(5);
  for (int i = 0; i < 300; ++i) {
    const Ray r{random_unit(rng) * 2.0, random_unit(rng)};
    const RayHit a = rc.intersect(r);
    const RayHit b = ref.intersect(r);
    ASSERT_EQ(a.hit, b.hit);
    if (a.hit) {
      EXPECT_EQ(a.triangle, b.triangle + junk);  // indices refer to the input mesh
      EXPECT_NEAR(a.t, b.t, 1e-15);
    }
    EXPECT_EQ(rc.count_crossings(r), ref.count_crossings(r));
  }
}

TEST(RayCasterTest, EmptyMeshAndMove) {
  const RayCaster empty{TriangleMesh{}};
  const Ray r{Vec3(0, 0, 2), Vec3(0, 0, -1)};
  EXPECT_FALSE(empty.intersect(r).hit);
  EXPECT_FALSE(empty.occluded(r));
  EXPECT_EQ(empty.count_crossings(r), 0);
  std::vector<Ray> rays(5, r);
  std::vector<RayHit> hits(5);
  empty.intersect(rays, hits);
  for (const RayHit& h : hits) EXPECT_FALSE(h.hit);

  RayCaster a(make_box(Vec3(1, 1, 1)));
  RayCaster b(std::move(a));
  EXPECT_NEAR(b.intersect(r).t, 1.5, 1e-15);
  RayCaster c{TriangleMesh{}};
  c = std::move(b);
  EXPECT_NEAR(c.intersect(r).t, 1.5, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// MeshBvh

// Closest point on a triangle by a different method: project onto the plane, keep the
// projection when it is inside, otherwise the best of the three edges.
Vec3 reference_closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  auto on_segment = [&](const Vec3& s0, const Vec3& s1) {
    const Vec3 d = s1 - s0;
    const double l2 = d.squaredNorm();
    const double t = l2 > 0 ? std::clamp((p - s0).dot(d) / l2, 0.0, 1.0) : 0.0;
    return Vec3(s0 + t * d);
  };
  const Vec3 n = (b - a).cross(c - a);
  if (n.squaredNorm() > 0) {
    const Vec3 q = p - n * ((p - a).dot(n) / n.squaredNorm());
    const double wa = (b - q).cross(c - q).dot(n);
    const double wb = (c - q).cross(a - q).dot(n);
    const double wc = (a - q).cross(b - q).dot(n);
    if (wa >= 0 && wb >= 0 && wc >= 0) return q;
  }
  Vec3 best = on_segment(a, b);
  for (const Vec3& s : {on_segment(b, c), on_segment(c, a)}) {
    if ((s - p).squaredNorm() < (best - p).squaredNorm()) best = s;
  }
  return best;
}

TEST(MeshBvhTest, ClosestPointOnTriangleMatchesIndependentMethod) {
  Rng rng(11);
  int faces = 0, edges = 0, vertices = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 a = random_unit(rng), b = random_unit(rng);
    // Every 10th triangle is degenerate (collinear corners).
    const Vec3 c = i % 10 == 0 ? Vec3(a + rng.uniform(-1, 2) * (b - a)) : random_unit(rng);
    const Vec3 p = 1.5 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const TrianglePoint tp = closest_point_on_triangle(p, a, b, c);
    const Vec3 ref = reference_closest_on_triangle(p, a, b, c);
    ASSERT_NEAR((tp.point - p).norm(), (ref - p).norm(), 1e-12) << i;
    EXPECT_LT((tp.point - ref).norm(), 1e-6) << i;
    EXPECT_NEAR(tp.barycentric.sum(), 1.0, 1e-12);
    EXPECT_GE(tp.barycentric.minCoeff(), -1e-12);
    EXPECT_LT(
        (tp.barycentric[0] * a + tp.barycentric[1] * b + tp.barycentric[2] * c - tp.point).norm(),
        1e-12);
    switch (tp.feature) {
      case TriangleFeature::kFace:
        ++faces;
        break;
      case TriangleFeature::kEdge:
        ++edges;
        EXPECT_EQ(tp.barycentric[(tp.index + 2) % 3], 0.0);
        break;
      case TriangleFeature::kVertex:
        ++vertices;
        EXPECT_EQ(tp.barycentric[tp.index], 1.0);
        break;
    }
  }
  EXPECT_GT(faces, 100);
  EXPECT_GT(edges, 100);
  EXPECT_GT(vertices, 100);
}

// Regular tetrahedron: its edges are so sharp (109.5° between face normals) that a sign taken
// from a single face normal goes wrong next to them; pseudo-normals must be used.
TriangleMesh make_tetrahedron(double s) {
  std::vector<Vec3> v = {s * Vec3(1, 1, 1), s * Vec3(1, -1, -1), s * Vec3(-1, 1, -1),
                         s * Vec3(-1, -1, 1)};
  std::vector<Tri> t = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  for (Tri& f : t) {  // orient outwards (the centroid is the origin)
    const Vec3 n = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]);
    if (n.dot(v[f[0]]) < 0) std::swap(f[1], f[2]);
  }
  return TriangleMesh(std::move(v), std::move(t));
}

std::vector<TriangleMesh> test_meshes() {
  std::vector<TriangleMesh> m;
  m.push_back(make_tetrahedron(0.05));
  m.push_back(make_icosphere(0.1, 3));
  m.push_back(make_torus(0.1, 0.03, 40, 16));
  m.push_back(make_box(Vec3(0.3, 0.2, 0.1), 4));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  m.push_back(make_cylinder(0.05, 0.2, 24).transformed(R, Vec3(0.3, -0.2, 1.0)));
  return m;
}

TEST(MeshBvhTest, ClosestPointMatchesBruteForce) {
  std::vector<TriangleMesh> meshes = test_meshes();
  TriangleMesh ycb = read_obj_or_empty(std::string(PICKPLAN_SHARED_DATA) +
                                       "/objects/ycb/YcbMustardBottle/"
                                       "textured_simple_reoriented.obj");
  if (!ycb.empty()) meshes.push_back(std::move(ycb));
  Rng rng(2024);
  for (const TriangleMesh& m : meshes) {
    const MeshBvh bvh(m);
    ASSERT_EQ(bvh.num_triangles(), m.num_triangles());
    EXPECT_LE(bvh.depth(), MeshBvh::kMaxDepth);
    EXPECT_LT((bvh.bounds().min - m.bounds().min).norm(), 1e-15);
    const int n_points = m.num_triangles() > 5000 ? 2000 : 3000;
    for (int i = 0; i < n_points; ++i) {
      const Vec3 p = random_in_box(rng, m.bounds(), 0.3 * m.bounds().diagonal());
      double best = kInf;
      for (std::size_t f = 0; f < m.num_triangles(); ++f) {
        const Vec3 q =
            closest_point_on_triangle(p, m.corner(f, 0), m.corner(f, 1), m.corner(f, 2)).point;
        best = std::min(best, (q - p).norm());
      }
      const ClosestPoint c = bvh.closest_point(p);
      ASSERT_TRUE(c.found);
      ASSERT_NEAR(c.distance, best, 1e-14)
          << "point " << i << " of mesh with " << m.num_triangles() << " triangles";
      EXPECT_NEAR((c.point - p).norm(), c.distance, 1e-14);
      // The reported triangle and barycentrics reproduce the point.
      const Vec3 q = c.barycentric[0] * m.corner(c.triangle, 0) +
                     c.barycentric[1] * m.corner(c.triangle, 1) +
                     c.barycentric[2] * m.corner(c.triangle, 2);
      EXPECT_LT((q - c.point).norm(), 1e-14);
      // A distance cap finds the point only when it is within the cap.
      const double cap = best * (rng.uniform() < 0.5 ? 0.99 : 1.01);
      EXPECT_EQ(bvh.closest_point(p, cap).found, best <= cap);
    }
  }
}

TEST(MeshBvhTest, BoxSignedDistanceMatchesAnalyticSdf) {
  const Vec3 size(0.3, 0.2, 0.1);
  const MeshBvh bvh(make_box(size, 2));
  Rng rng(9);
  int inside = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec3 p(rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2));
    const double expected = box_sdf(p, 0.5 * size);
    ASSERT_NEAR(bvh.signed_distance(p), expected, 1e-14) << p.transpose();
    EXPECT_EQ(bvh.inside(p), expected < 0);
    inside += expected < 0;
  }
  EXPECT_GT(inside, 100);
  // Points whose closest feature is a vertex or an edge, exactly along the diagonal.
  EXPECT_NEAR(bvh.signed_distance(Vec3(0.25, 0.2, 0.1)), box_sdf(Vec3(0.25, 0.2, 0.1), 0.5 * size),
              1e-15);
  EXPECT_NEAR(bvh.signed_distance(Vec3(0.0, 0.2, 0.1)), box_sdf(Vec3(0.0, 0.2, 0.1), 0.5 * size),
              1e-15);
}

TEST(MeshBvhTest, WindingNumberValues) {
  const TriangleMesh s = make_icosphere(0.2, 2);
  const MeshBvh bvh(s);
  EXPECT_NEAR(bvh.winding_number(Vec3(0.01, 0.02, -0.03)), 1.0, 1e-12);
  EXPECT_NEAR(bvh.winding_number(Vec3(0.5, 0.0, 0.0)), 0.0, 1e-12);
  EXPECT_NEAR(bvh.winding_number(Vec3(30, -20, 10)), 0.0, 1e-12);
  // Reversed orientation: -1 inside.
  std::vector<Tri> flipped = s.triangles();
  for (Tri& t : flipped) std::swap(t[1], t[2]);
  const MeshBvh inv(TriangleMesh(s.vertices(), flipped));
  EXPECT_NEAR(inv.winding_number(Vec3(0.01, 0.02, -0.03)), -1.0, 1e-12);
  // An open mesh (box without its top face) seen from its centre: 5/6.
  const TriangleMesh box = make_box(Vec3(1, 1, 1));
  std::vector<Tri> open;
  for (std::size_t f = 0; f < box.num_triangles(); ++f) {
    if (box.face_normal(f).z() < 0.5) open.push_back(box.triangle(f));
  }
  const MeshBvh ob(TriangleMesh(box.vertices(), open));
  EXPECT_NEAR(ob.winding_number(Vec3::Zero()), 5.0 / 6.0, 1e-12);
}

TEST(MeshBvhTest, DegenerateAndNonFiniteTrianglesDoNotCrash) {
  std::size_t junk = 0;
  const TriangleMesh m = box_with_junk(&junk);
  const MeshBvh bvh(m);
  EXPECT_EQ(bvh.num_triangles(), m.num_triangles() - 3);  // three have non-finite corners
  Rng rng(17);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    // The finite junk lies inside the box or on its edges, so outside the box the distance is
    // the box's; the zero-length junk edges must not disturb the sign either.
    const double d = bvh.signed_distance(p);
    const double expected = box_sdf(p, Vec3::Constant(0.5));
    if (expected > 0) {
      ASSERT_NEAR(d, expected, 1e-14) << p.transpose();
    } else {
      ASSERT_LE(std::abs(d), -expected + 1e-14);
    }
    EXPECT_NEAR(bvh.winding_number(p), expected < 0 ? 1.0 : 0.0, 1e-9);
  }
}

TEST(MeshBvhTest, PathologicalSpacingKeepsDepthBounded) {
  // 3000 tiny triangles at x = 2^-i: SAH alone would make a chain thousands deep.
  std::vector<Vec3> v;
  std::vector<Tri> t;
  for (int i = 0; i < 3000; ++i) {
    const double x = std::ldexp(1.0, -(i % 1000)) + 1e-3 * (i / 1000);
    const auto b = static_cast<std::uint32_t>(v.size());
    v.emplace_back(x, 0, 0);
    v.emplace_back(x, 1e-9, 0);
    v.emplace_back(x, 0, 1e-9);
    t.push_back({b, b + 1, b + 2});
  }
  const TriangleMesh m(std::move(v), std::move(t));
  const MeshBvh bvh(m);
  EXPECT_LE(bvh.depth(), MeshBvh::kMaxDepth);
  Rng rng(1);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(rng.uniform(-0.1, 1.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
    double best = kInf;
    for (std::size_t f = 0; f < m.num_triangles(); ++f) {
      best = std::min(
          best,
          (closest_point_on_triangle(p, m.corner(f, 0), m.corner(f, 1), m.corner(f, 2)).point - p)
              .norm());
    }
    ASSERT_NEAR(bvh.closest_point(p).distance, best, 1e-15);
  }
}

TEST(MeshBvhTest, EmptyMeshAndInvalidInput) {
  const MeshBvh empty{TriangleMesh{}};
  EXPECT_TRUE(empty.empty());
  EXPECT_FALSE(empty.closest_point(Vec3::Zero()).found);
  EXPECT_EQ(empty.signed_distance(Vec3::Zero()), kInf);
  EXPECT_FALSE(empty.inside(Vec3::Zero()));
  EXPECT_EQ(empty.winding_number(Vec3::Zero()), 0.0);

  const MeshBvh bvh(make_box(Vec3(1, 1, 1)));
  EXPECT_THROW(bvh.closest_point(Vec3(kNaN, 0, 0)), InputError);
  EXPECT_THROW(bvh.closest_point(Vec3::Zero(), -1.0), InputError);
  EXPECT_THROW(bvh.closest_point(Vec3::Zero(), kNaN), InputError);
  EXPECT_THROW(bvh.signed_distance(Vec3(0, kInf, 0)), InputError);
  EXPECT_THROW(bvh.winding_number(Vec3(0, 0, kNaN)), InputError);
}

// An open box (no top face, outward normals): far above its opening the closest feature is a
// boundary edge of a wall, whose pseudo-normal (the wall's own normal) points away, so the sign
// alone says "inside"; inside() is false outside the mesh's bounds, whatever the sign.
TEST(MeshBvhTest, OpenMeshIsNeverInsideOutsideItsBounds) {
  const TriangleMesh box = make_box(Vec3(0.1, 0.1, 0.05));
  std::vector<Tri> tris;
  for (std::size_t f = 0; f < box.triangles().size(); ++f) {
    if (box.face_normal(f).z() < 0.9) tris.push_back(box.triangles()[f]);
  }
  ASSERT_EQ(tris.size() + 2, box.triangles().size());
  const TriangleMesh cup(box.vertices(), tris);
  const MeshBvh bvh(cup);
  for (const Vec3& p : {Vec3(0, 0, 0.2), Vec3(0.01, -0.02, 1.0), Vec3(0, 0.03, 0.026)}) {
    EXPECT_LT(bvh.signed_distance(p), 0) << p.transpose();  // the sign artefact
    EXPECT_FALSE(bvh.inside(p)) << p.transpose();
  }
  // Within the bounds the pseudo-normal still decides (below the rim, between the walls).
  EXPECT_TRUE(bvh.inside(Vec3(0, 0, 0)));
  EXPECT_TRUE(bvh.inside(Vec3(0.04, 0.03, 0.02)));
  EXPECT_FALSE(bvh.inside(Vec3(0.06, 0, 0)));
  EXPECT_THROW(bvh.inside(Vec3(kNaN, 0, 0)), InputError);
}

// ---------------------------------------------------------------------------------------------
// Inside tests: pseudo-normal sign vs. winding number vs. ray parity.

TEST(InsideQueryTest, InsideAgreesWithWindingNumberAndRayParity) {
  Rng rng(77);
  for (const TriangleMesh& m : test_meshes()) {
    const MeshBvh bvh(m);
    const RayCaster rc(m);
    int n_inside = 0, n_tested = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vec3 p = random_in_box(rng, m.bounds(), 0.1 * m.bounds().diagonal());
      const double sd = bvh.signed_distance(p);
      if (std::abs(sd) < 1e-6) continue;
      ++n_tested;
      const bool in = bvh.inside(p);
      EXPECT_EQ(in, sd < 0);
      const double w = bvh.winding_number(p);
      ASSERT_EQ(in, w > 0.5) << "point " << p.transpose() << " sd " << sd << " w " << w;
      EXPECT_NEAR(w, in ? 1.0 : 0.0, 1e-9);
      EXPECT_EQ(rc.count_crossings(Ray{p, random_unit(rng)}) % 2 == 1, in) << p.transpose();
      n_inside += in;
    }
    EXPECT_GT(n_inside, 100);
    EXPECT_GT(n_tested - n_inside, 100);
  }
}

}  // namespace
}  // namespace pickplan::geometry
