#pragma once
// Exact 2-D convex hull of integer points (the contact patch of a pad: touching points on a
// 1 nm grid in the plane of the pad), for thousands of points with many copies.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace pickplan::hand::detail {

struct GridPoint {
  std::int64_t x, y;
  std::uint32_t id;  // the caller's index of the point
};

/// A vertex of the hull and its copies: points[first, last) after the call all lie at (x, y);
/// id is the smallest id among them.
struct HullVertex {
  std::int64_t x, y;
  std::uint32_t id;
  std::uint32_t first, last;
};

/// Strict convex hull of `points` (collinear and repeated points are not vertices),
/// counter-clockwise from the lowest (x, y); fewer than three distinct points, or all on one
/// line, give an empty hull. Reorders `points` (points strictly inside the hull may be
/// removed: those strictly inside the octagon of the extreme points in eight directions are
/// dropped before the sort, Akl–Toussaint). Coordinates must stay within ±2^30 of each other
/// (cross products in 64 bits). `hull` is cleared first; no allocation once the buffers have
/// grown. With a tolerance t > 0 (grid units), a vertex within t of the chord of its
/// neighbours is dropped too (rounding to the grid makes collinear points turn by a unit).
void convex_hull_2d(std::vector<GridPoint>& points, std::vector<HullVertex>& hull,
                    double tolerance = 0);

/// Twice the hull's area (grid units²).
double hull_area2(const std::vector<HullVertex>& hull);

/// The indices of at most `keep` (>= 3) of the hull's vertices, in order: the vertex whose
/// removal loses the least area goes first, repeatedly (Visvalingam–Whyatt), so the corners
/// that shape the region stay whatever the tessellation added along its edges.
void simplify_hull(const std::vector<HullVertex>& hull, std::size_t keep,
                   std::vector<std::size_t>& kept);

}  // namespace pickplan::hand::detail
