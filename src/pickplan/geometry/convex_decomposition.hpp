#pragma once
// Convex decomposition of a closed mesh for physics engines that collide convex shapes only
// (MuJoCo collides each mesh as its convex hull).
//
// Method (pickplan's own, exact hulls, no voxels): the solid is cut by planes of any
// orientation into convex cells; a piece is the convex hull of the solid inside its cell,
// computed exactly from the mesh triangles clipped to the cell (Sutherland–Hodgman against each
// of its half-spaces) plus the cell's vertices that lie inside the solid. Pieces lie in
// disjoint cells, so their union's volume is the sum of their hull volumes, and that union
// contains the solid: the decomposition never leaves part of the object out, it only over-fills
// concave regions. The solid's volume inside a cell is exact too (divergence theorem over the
// clipped surface and one cap polygon per facet; see solid_volume in the .cpp).
//
// Greedy refinement: each piece knows its best cut, the candidate plane that minimises the two
// halves' hull volumes, among axis-aligned planes across its hull and, with `oblique_cuts`, the
// planes of the faces at its reflex edges and planes through its deepest concavity points (the
// surface points farthest inside the hull along their normal, e.g. the middle of a hole's wall
// or a tooth gap's root) at several angles about the surface normal, refined by a few rounds of
// small shifts and tilts. A cut that gains little by volume (a hole cut in half still fills both
// hulls) gives way to the oblique cut leaving the shallowest concavity in its halves. The piece
// whose cut gains the most is cut next, until the excess is at most `max_volume_error` × the
// mesh volume, or `max_pieces` are reached with the excess at most `acceptable_volume_error`,
// or `hard_max_pieces` are reached.
#include <string>
#include <vector>

#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

struct ConvexDecompositionSettings {
  /// Stop when (Σ hull volumes − mesh volume) ≤ this × mesh volume.
  double max_volume_error = 0.03;
  /// Stop at this many pieces when the error is at most `acceptable_volume_error` by then ...
  int max_pieces = 64;
  /// ... else keep cutting until it is, up to `hard_max_pieces` pieces.
  double acceptable_volume_error = 0.05;
  int hard_max_pieces = 256;
  /// Candidate axis-aligned cut planes per axis, evenly spaced across a piece's hull.
  int cuts_per_axis = 7;
  /// Also try oblique planes (face planes at reflex edges, planes through concavity points,
  /// refinement); false: axis-aligned cuts only (cells are then boxes).
  bool oblique_cuts = true;
  /// Budget in seconds for the whole decomposition (the best result so far is returned, with
  /// `budget_exhausted` set, when it runs out). Non-positive: unlimited.
  double budget_s = 60;
  /// Read and write the disk cache (cache::cache_dir()/convex/KEY.bin, KEY hashed from the
  /// mesh's vertices and triangles and the settings above but the budget). A decomposition cut
  /// short by the budget is never stored.
  bool use_cache = true;
};

/// The points x with normal · x ≤ offset (normal a unit vector).
struct HalfSpace {
  Vec3 normal = Vec3::Zero();
  double offset = 0;
};

struct ConvexDecomposition {
  std::vector<TriangleMesh> pieces;  ///< convex hulls, outward wound
  /// The convex cell each piece was cut to: the intersection of its half-spaces (the cell's
  /// facets). Cells do not overlap; each piece lies in its cell.
  std::vector<std::vector<HalfSpace>> cells;
  /// m³ of the solid inside each piece's cell (exact; they sum to mesh_volume).
  std::vector<double> solid_volumes;
  double mesh_volume = 0;            ///< m³ of the input solid
  double hull_volume = 0;            ///< m³, Σ piece volumes (the union's volume)
  /// hull_volume / mesh_volume − 1: relative over-fill (≥ 0 up to rounding).
  double volume_error = 0;
  bool budget_exhausted = false;
  bool from_cache = false;  ///< read from the disk cache
  double time_s = 0;
};

/// Throws InputError when the mesh is empty, has non-finite coordinates or does not enclose a
/// positive volume (open or inward-wound meshes: repair them first).
ConvexDecomposition convex_decomposition(const TriangleMesh& mesh,
                                         const ConvexDecompositionSettings& settings = {});

/// The cache key of a decomposition: 16 hex digits.
std::string convex_decomposition_key(const TriangleMesh& mesh,
                                     const ConvexDecompositionSettings& settings);

}  // namespace pickplan::geometry
