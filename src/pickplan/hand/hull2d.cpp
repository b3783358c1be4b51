#include "pickplan/hand/detail/hull2d.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pickplan::hand::detail {
namespace {

// Twice the signed area of (o, a, b): > 0 when b lies left of o → a.
std::int64_t cross(std::int64_t ox, std::int64_t oy, std::int64_t ax, std::int64_t ay,
                   std::int64_t bx, std::int64_t by) {
  return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox);
}

// Drops the points strictly inside the octagon of the extreme points in the directions -x,
// -x-y, -y, x-y, x, x+y, y, y-x (counter-clockwise): they are strictly inside the hull.
void octagon_prefilter(std::vector<GridPoint>& pts) {
  if (pts.size() <= 16) return;
  auto key = [](const GridPoint& p, int d) -> std::int64_t {
    switch (d) {
      case 0:
        return -p.x;
      case 1:
        return -p.x - p.y;
      case 2:
        return -p.y;
      case 3:
        return p.x - p.y;
      case 4:
        return p.x;
      case 5:
        return p.x + p.y;
      case 6:
        return p.y;
      default:
        return p.y - p.x;
    }
  };
  std::size_t ext[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (std::size_t i = 1; i < pts.size(); ++i)
    for (int d = 0; d < 8; ++d)
      if (key(pts[i], d) > key(pts[ext[d]], d)) ext[d] = i;
  // The extremes in hull order, repeated ones once: a convex polygon (possibly degenerate).
  std::int64_t ox[8], oy[8];
  int m = 0;
  for (int d = 0; d < 8; ++d) {
    const GridPoint& q = pts[ext[d]];
    if (m == 0 || q.x != ox[m - 1] || q.y != oy[m - 1]) ox[m] = q.x, oy[m++] = q.y;
  }
  while (m > 1 && ox[m - 1] == ox[0] && oy[m - 1] == oy[0]) --m;
  if (m < 3) return;
  std::erase_if(pts, [&](const GridPoint& p) {
    for (int e = 0; e < m; ++e) {
      const int f = e + 1 == m ? 0 : e + 1;
      if (cross(ox[e], oy[e], ox[f], oy[f], p.x, p.y) <= 0) return false;  // on or outside
    }
    return true;  // strictly inside every edge (a line of extremes removes nothing)
  });
}

}  // namespace

void convex_hull_2d(std::vector<GridPoint>& points, std::vector<HullVertex>& hull,
                    double tolerance) {
  hull.clear();
  octagon_prefilter(points);
  std::sort(points.begin(), points.end(), [](const GridPoint& a, const GridPoint& b) {
    return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.id < b.id;
  });
  // Distinct points (runs of copies) as hull-vertex candidates, in (x, y) order.
  thread_local std::vector<HullVertex> distinct;  // reused: hot kernel (bench_closing)
  distinct.clear();
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    const GridPoint& p = points[i];
    if (!distinct.empty() && distinct.back().x == p.x && distinct.back().y == p.y) {
      distinct.back().last = i + 1;
      continue;
    }
    distinct.push_back({p.x, p.y, p.id, i, i + 1});
  }
  if (distinct.size() < 3) return;
  // Monotone chain (Andrew): lower hull left to right, upper hull right to left; a turn that
  // is not strictly counter-clockwise drops the middle point.
  // Keeps a (between o and b) only when it lies more than `tolerance` left of o → b.
  auto drop = [tolerance](const HullVertex& o, const HullVertex& a, const HullVertex& b) {
    const std::int64_t c = cross(o.x, o.y, a.x, a.y, b.x, b.y);
    if (c <= 0) return true;
    if (tolerance <= 0) return false;
    const double dx = static_cast<double>(b.x - o.x), dy = static_cast<double>(b.y - o.y);
    return static_cast<double>(c) <= tolerance * std::sqrt(dx * dx + dy * dy);
  };
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = hull.size();
    for (std::size_t i = 0; i < distinct.size(); ++i) {
      const HullVertex& c = pass == 0 ? distinct[i] : distinct[distinct.size() - 1 - i];
      while (hull.size() >= start + 2 && drop(hull[hull.size() - 2], hull.back(), c)) {
        hull.pop_back();
      }
      hull.push_back(c);
    }
    hull.pop_back();
  }
  if (hull.size() < 3) hull.clear();  // all on one line
}

double hull_area2(const std::vector<HullVertex>& hull) {
  double area2 = 0;
  for (std::size_t i = 1; i + 1 < hull.size(); ++i) {
    const auto &o = hull[0], &a = hull[i], &b = hull[i + 1];
    area2 += static_cast<double>(cross(o.x, o.y, a.x, a.y, b.x, b.y));
  }
  return area2;
}

void simplify_hull(const std::vector<HullVertex>& hull, std::size_t keep,
                   std::vector<std::size_t>& kept) {
  kept.resize(hull.size());
  for (std::size_t i = 0; i < hull.size(); ++i) kept[i] = i;
  keep = std::max<std::size_t>(keep, 3);
  while (kept.size() > keep) {
    std::size_t worst = 0;
    double least = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const auto& o = hull[kept[(i + kept.size() - 1) % kept.size()]];
      const auto& a = hull[kept[i]];
      const auto& b = hull[kept[(i + 1) % kept.size()]];
      const auto area = static_cast<double>(cross(o.x, o.y, a.x, a.y, b.x, b.y));
      if (area < least) least = area, worst = i;
    }
    kept.erase(kept.begin() + static_cast<std::ptrdiff_t>(worst));
  }
}

}  // namespace pickplan::hand::detail
