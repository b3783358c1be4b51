#pragma once
// The convex cells of the convex decomposition and the mesh's surface clipped to them.
//
// A Cell is a bounded convex polytope: its facet planes (each with an id unique within one
// decomposition) and its vertices, each with the ids of the planes it lies on. Two vertices
// that share two plane ids span an edge (the intersection of two faces of a convex polytope is
// a face, and one on a line holding two vertices is the edge between them), so the edges need
// no separate structure. ClippedSurface holds the mesh triangles clipped to a cell
// (Sutherland–Hodgman), each vertex tagged with the ids of the planes it was cut on, so that
// the segments where the surface meets a facet can be found again: a polygon edge whose two
// ends carry the same id lies on that plane.
#include <array>
#include <cstdint>
#include <vector>

#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry::detail {

/// The half-space n·x ≤ d (n a unit vector); `id` names the plane within one decomposition.
struct CellPlane {
  Vec3 n = Vec3::Zero();
  double d = 0;
  int id = -1;
};

/// Up to two plane ids (-1: none) a point lies on.
using PlaneTags = std::array<int, 2>;

/// `t` with `id` added (a third id is dropped: a point on three cut planes at once is a cell
/// vertex, never inside a triangle for the perturbed planes the decomposition uses).
inline PlaneTags with_tag(PlaneTags t, int id) {
  if (t[0] == id || t[1] == id) return t;
  if (t[0] < 0) {
    t[0] = id;
  } else if (t[1] < 0) {
    t[1] = id;
  }
  return t;
}

/// The ids in both.
inline PlaneTags common_tags(const PlaneTags& a, const PlaneTags& b) {
  PlaneTags t{-1, -1};
  int n = 0;
  for (int x : a) {
    if (x >= 0 && (x == b[0] || x == b[1])) t[n++] = x;
  }
  return t;
}

struct Cell {
  std::vector<CellPlane> planes;  ///< facets only (planes touching < 3 vertices are dropped)
  std::vector<Vec3> vertices;
  std::vector<std::vector<int>> on;  ///< per vertex: the ids of the planes through it, sorted
  std::vector<char> inside;          ///< per vertex: inside the solid

  Aabb bounds() const;
  /// The index in `planes` of plane `id`, or -1.
  int plane_index(int id) const;
  /// Calls f(i, j, a, b) for every edge (vertices i < j, on the planes with ids a and b).
  template <class F>
  void for_each_edge(F&& f) const {
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      for (std::size_t j = i + 1; j < vertices.size(); ++j) {
        int common[2];
        int n = 0;
        for (int a : on[i]) {
          for (int b : on[j]) {
            if (a == b && n < 2) common[n++] = a;
          }
        }
        if (n == 2) f(i, j, common[0], common[1]);
      }
    }
  }
};

/// The box as a cell with plane ids 0..5; its corners are marked outside.
Cell box_cell(const Aabb& box);

/// The part of `cell` with n·x ≤ d (`plane`), its vertices within `eps` of the plane taken as
/// on it. New vertices (on the cell's edges) get inside = -1 (unknown): the caller tests them.
/// Returns an empty cell when the plane does not cut the cell into two parts.
Cell clip_cell(const Cell& cell, const CellPlane& plane, double eps);

/// Mesh triangles clipped to a cell: polygon k has vertices points[start[k] .. start[k + 1]).
struct ClippedSurface {
  std::vector<Vec3> points;
  std::vector<PlaneTags> tags;
  std::vector<std::uint32_t> start{0};
  std::vector<std::uint32_t> face;  ///< the mesh triangle of each polygon

  std::size_t size() const { return face.size(); }
  void clear() {
    points.clear(), tags.clear(), face.clear();
    start.assign(1, 0);
  }
};

/// Every triangle of `mesh`, unclipped.
ClippedSurface whole_surface(const TriangleMesh& mesh);

/// `in` clipped to n·x ≤ d (`plane`) into `out` (cleared first). Polygons entirely on the other
/// side are dropped.
void clip_surface(const ClippedSurface& in, const CellPlane& plane, ClippedSurface& out);

}  // namespace pickplan::geometry::detail
