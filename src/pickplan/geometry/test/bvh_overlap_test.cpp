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

}  // namespace
}  // namespace pickplan::geometry
