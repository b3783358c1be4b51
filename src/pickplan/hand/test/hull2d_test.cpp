#include "pickplan/hand/detail/hull2d.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <utility>

#include "pickplan/core/rng.hpp"

namespace pickplan::hand::detail {
namespace {

using P = std::pair<std::int64_t, std::int64_t>;

std::int64_t cross(const P& o, const P& a, const P& b) {
  return (a.first - o.first) * (b.second - o.second) - (a.second - o.second) * (b.first - o.first);
}

// Brute force: a distinct point is a strict hull vertex iff it lies in no triangle (edges
// included) and on no segment of the other distinct points.
std::set<P> reference_vertices(const std::set<P>& distinct) {
  const std::vector<P> v(distinct.begin(), distinct.end());
  std::set<P> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    bool covered = false;
    for (std::size_t a = 0; a < v.size() && !covered; ++a) {
      for (std::size_t b = a + 1; b < v.size() && !covered; ++b) {
        if (a == i || b == i) continue;
        // on segment ab
        if (cross(v[a], v[b], v[i]) == 0 && std::min(v[a].first, v[b].first) <= v[i].first &&
            v[i].first <= std::max(v[a].first, v[b].first) &&
            std::min(v[a].second, v[b].second) <= v[i].second &&
            v[i].second <= std::max(v[a].second, v[b].second))
          covered = true;
        for (std::size_t c = b + 1; c < v.size() && !covered; ++c) {
          if (c == i) continue;
          const auto d1 = cross(v[a], v[b], v[i]), d2 = cross(v[b], v[c], v[i]),
                     d3 = cross(v[c], v[a], v[i]);
          const bool neg = d1 < 0 || d2 < 0 || d3<0, pos = d1> 0 || d2 > 0 || d3 > 0;
          if (!(neg && pos) && cross(v[a], v[b], v[c]) != 0) covered = true;
        }
      }
    }
    if (!covered) out.insert(v[i]);
  }
  if (out.size() < 3) out.clear();  // a line or fewer than three points: no hull
  return out;
}

// Random point sets (many copies and collinear points on a small grid; large coordinates;
// clusters over 16 points so that the octagon prefilter runs) against the brute force: the
// same vertices, counter-clockwise from the lowest (x, y), strictly convex, and each vertex's
// copies (all input points at it, smallest id first).
TEST(Hull2d, MatchesBruteForceOnRandomSetsWithCopiesAndCollinearPoints) {
  Rng rng(11);
  std::vector<GridPoint> pts;
  std::vector<HullVertex> hull;
  int with_hull = 0, prefiltered = 0;
  for (int t = 0; t < 3000; ++t) {
    const int n = 1 + static_cast<int>(rng.uniform_int(70));
    const std::int64_t range = t % 3 == 0 ? 6 : t % 3 == 1 ? 40 : 200000000;
    const std::int64_t base = t % 5 == 0 ? -123456789 : 0;
    std::vector<GridPoint> input;
    for (int i = 0; i < n; ++i) {
      const std::int64_t x = base + static_cast<std::int64_t>(rng.uniform_int(range));
      const std::int64_t y = t % 7 == 0 ? x - base  // all on one line
                                        : base + static_cast<std::int64_t>(rng.uniform_int(range));
      input.push_back({x, y, static_cast<std::uint32_t>(i)});
      if (i > 0 && rng.uniform(0, 1) < 0.3)
        input.push_back({x, y, static_cast<std::uint32_t>(100 + i)});  // a copy
    }
    for (std::size_t i = input.size(); i > 1; --i)
      std::swap(input[i - 1], input[rng.uniform_int(i)]);
    std::set<P> distinct;
    for (const auto& p : input) distinct.insert({p.x, p.y});
    const std::set<P> expected = reference_vertices(distinct);
    pts = input;
    convex_hull_2d(pts, hull);
    prefiltered += pts.size() < input.size();
    std::set<P> got;
    for (const auto& h : hull) got.insert({h.x, h.y});
    ASSERT_EQ(got, expected) << "set " << t << " of " << input.size() << " points";
    ASSERT_EQ(got.size(), hull.size()) << t;
    if (hull.empty()) continue;
    ++with_hull;
    EXPECT_EQ(P(hull[0].x, hull[0].y), *expected.begin()) << t;
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const auto& a = hull[i];
      const auto& b = hull[(i + 1) % hull.size()];
      const auto& c = hull[(i + 2) % hull.size()];
      EXPECT_GT(cross({a.x, a.y}, {b.x, b.y}, {c.x, c.y}), 0) << t;
      std::uint32_t min_id = UINT32_MAX;
      int copies = 0;
      for (const auto& p : input) {
        if (p.x == a.x && p.y == a.y) min_id = std::min(min_id, p.id), ++copies;
      }
      EXPECT_EQ(a.id, min_id) << t;
      ASSERT_EQ(static_cast<int>(a.last - a.first), copies) << t;
      for (std::uint32_t k = a.first; k < a.last; ++k) {
        EXPECT_TRUE(pts[k].x == a.x && pts[k].y == a.y) << t;
      }
    }
  }
  EXPECT_GT(with_hull, 2000);
  EXPECT_GT(prefiltered, 500);  // the prefilter removed points in many sets
}

}  // namespace
}  // namespace pickplan::hand::detail
