#include <gtest/gtest.h>

#include <set>

#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/geometry/primitives.hpp"

namespace pickplan::geometry {
namespace {

TEST(MeshBvhOverlap, MatchesBruteForceOnRandomBoxes) {
  const TriangleMesh m = make_torus(0.1, 0.03, 64, 32);
  const MeshBvh bvh(m);
  Rng rng(3);
  for (int t = 0; t < 300; ++t) {
    Aabb q;
    const Vec3 c(rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), rng.uniform(-0.05, 0.05));
    const Vec3 h(rng.uniform(0, 0.05), rng.uniform(0, 0.05), rng.uniform(0, 0.05));
    q.extend(c - h);
    q.extend(c + h);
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

}  // namespace
}  // namespace pickplan::geometry
