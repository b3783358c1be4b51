#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <set>
#include <vector>

#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/primitives.hpp"

namespace pickplan::geometry {
namespace {

// A random query box about the torus: centre in ±(0.15, 0.15, 0.05), half sizes up to h_max.
Aabb random_box(Rng& rng, const Vec3& h_max) {
  Aabb q;
  const Vec3 c(rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), rng.uniform(-0.05, 0.05));
  const Vec3 h(rng.uniform(0, h_max.x()), rng.uniform(0, h_max.y()), rng.uniform(0, h_max.z()));
  q.extend(c - h);
  q.extend(c + h);
  return q;
}

TEST(MeshBvhOverlap, MatchesBruteForceOnRandomBoxes) {
  const TriangleMesh m = make_torus(0.1, 0.03, 64, 32);
  const MeshBvh bvh(m);
  Rng rng(3);
  for (int t = 0; t < 300; ++t) {
    const Aabb q = random_box(rng, Vec3(0.05, 0.05, 0.05));
    std::multiset<std::uint32_t> got;
    bvh.for_each_overlap(q, [&](std::uint32_t f) { got.insert(f); });
    std::multiset<std::uint32_t> want;
    for (std::uint32_t f = 0; f < m.num_triangles(); ++f) {
      Aabb b;
      for (int k = 0; k < 3; ++k) b.extend(m.corner(f, k));
      if ((b.min.array() <= q.max.array()).all() && (b.max.array() >= q.min.array()).all()) {
        want.insert(f);
      }
    }
    ASSERT_EQ(got, want) << t;
  }
}

// The ordered search with corners: the tree's copies are the mesh's corners and normals, the
// visits those of for_each_overlap_ordered, and a +inf bound skips exactly the subtrees it
// marks (the triangles that can matter, those in a query slab, are all still visited, in the
// same order).
TEST(MeshBvhOrdered, CornersAndInfiniteBoundsSkipOnlyMarkedSubtrees) {
  const TriangleMesh m = make_torus(0.1, 0.03, 96, 48);
  const MeshBvh bvh(m);
  Rng rng(7);
  for (int t = 0; t < 200; ++t) {
    const Aabb q = random_box(rng, Vec3(0.08, 0.08, 0.05));
    // Slab |y - y0| <= w: the triangles of interest; key: lowest x (nearest-first along +x).
    const double y0 = rng.uniform(-0.12, 0.12), w = rng.uniform(0.001, 0.03);
    const double reach = rng.uniform(0, 0.05);  // keep triangles within this of the first x
    auto in_slab = [&](double lo, double hi) { return hi >= y0 - w && lo <= y0 + w; };
    auto run = [&](bool mark, bool corners) {
      std::vector<std::uint32_t> seen;
      double best = std::numeric_limits<double>::infinity();
      auto bound = [&](const Vec3& lo, const Vec3& hi) {
        if (mark && !in_slab(lo.y(), hi.y())) return std::numeric_limits<double>::infinity();
        return lo.x();
      };
      auto visit = [&](std::uint32_t f, const Vec3* P) {
        const double ylo = std::min({P[0].y(), P[1].y(), P[2].y()});
        const double yhi = std::max({P[0].y(), P[1].y(), P[2].y()});
        if (!in_slab(ylo, yhi)) return best + reach;
        const double x = std::min({P[0].x(), P[1].x(), P[2].x()});
        if (x <= best + reach) seen.push_back(f);
        best = std::min(best, x);
        return best + reach;
      };
      if (corners) {
        bvh.for_each_overlap_ordered_corners(
            q, bound, [&](std::uint32_t f, const Vec3* P, const Vec3& n) -> double {
              for (int k = 0; k < 3; ++k) EXPECT_EQ(P[k], m.corner(f, k));
              EXPECT_EQ(n, m.face_normal(f));
              return visit(f, P);
            });
      } else {
        bvh.for_each_overlap_ordered(q, bound, [&](std::uint32_t f) -> double {
          const Vec3 P[3] = {m.corner(f, 0), m.corner(f, 1), m.corner(f, 2)};
          return visit(f, P);
        });
      }
      std::erase_if(seen, [&](std::uint32_t f) {
        return std::min({m.corner(f, 0).x(), m.corner(f, 1).x(), m.corner(f, 2).x()}) >
               best + reach;
      });
      return seen;
    };
    const auto plain = run(false, false);
    ASSERT_EQ(run(true, false), plain) << t;
    ASSERT_EQ(run(true, true), plain) << t;
    ASSERT_EQ(run(false, true), plain) << t;
  }
}

// A finely tessellated box (6 faces of 40 x 40 x 2 triangles): its tree holds planar patches
// (subtrees of one face); taking every patch offered whole, the patches and the triangles
// visited one by one cover every triangle once; each patch's hull lies on its face, inside
// it, counter-clockwise about the normal, with an area at least the patch's, and its corner
// counts sum to at most three per triangle. A sphere (no two triangles coplanar) has none.
TEST(MeshBvhPlanar, PatchesOfADenseBoxLieOnItsFaces) {
  const Vec3 size(0.03, 0.04, 0.05);
  const TriangleMesh box = make_box(size, 40);
  const MeshBvh bvh(box);
  ASSERT_GT(bvh.num_planar_patches(), 6u);
  Aabb all;
  all.extend(Vec3::Constant(-1));
  all.extend(Vec3::Constant(1));
  std::size_t by_patch = 0, one_by_one = 0, taken = 0;
  bvh.for_each_overlap_ordered_planar(
      all, [](const Vec3&, const Vec3&) { return 0.0; },
      [&](const MeshBvh::PlanarPatch& p, double& cutoff) {
        cutoff = 1;
        ++taken;
        by_patch += p.triangles;
        EXPECT_GE(p.triangles, MeshBvh::kMinPatchTriangles);
        EXPECT_NEAR(p.normal.cwiseAbs().maxCoeff(), 1.0, 1e-12);
        int axis = 0;
        p.normal.cwiseAbs().maxCoeff(&axis);
        const double face = 0.5 * size[axis] * (p.normal[axis] > 0 ? 1 : -1);
        EXPECT_NEAR(p.area_normal.norm(), p.area_normal.dot(p.normal), 1e-15);
        EXPECT_NEAR(p.normal_sum.norm(), p.triangles, 1e-9);
        EXPECT_GE(p.hull_size, 3u);
        double area2 = 0;
        std::uint32_t corners = 0;
        for (std::uint32_t i = 0; i < p.hull_size; ++i) {
          const Vec3& a = p.hull[i];
          EXPECT_NEAR(a[axis], face, 1e-12);
          EXPECT_TRUE(((a.cwiseAbs() - 0.5 * size).array() <= 1e-12).all());
          EXPECT_TRUE(a.x() <= p.hi.x() && a.x() >= p.lo.x() && a.y() <= p.hi.y() &&
                      a.y() >= p.lo.y() && a.z() <= p.hi.z() && a.z() >= p.lo.z());
          const Vec3& b = p.hull[(i + 1) % p.hull_size];
          const Vec3& c = p.hull[(i + 2) % p.hull_size];
          EXPECT_GT((b - a).cross(c - b).dot(p.normal), 0) << "not counter-clockwise";
          area2 += (a - p.hull[0]).cross(b - p.hull[0]).dot(p.normal);
          EXPECT_EQ(box.vertices()[p.hull_ids[i]], a);
          EXPECT_GE(p.hull_corners[i], 1u);
          corners += p.hull_corners[i];
        }
        EXPECT_GE(0.5 * area2, p.area_normal.norm() * (1 - 1e-9));
        EXPECT_LE(corners, 3 * p.triangles);
        return true;
      },
      [&](std::uint32_t, const Vec3*, const Vec3&, const std::uint32_t*) {
        ++one_by_one;
        return 1.0;
      });
  EXPECT_GT(taken, 0u);
  EXPECT_EQ(by_patch + one_by_one, box.num_triangles());
  EXPECT_GT(by_patch, box.num_triangles() / 2);
  const MeshBvh sphere(make_icosphere(0.05, 3));
  EXPECT_EQ(sphere.num_planar_patches(), 0u);
}

}  // namespace
}  // namespace pickplan::geometry
