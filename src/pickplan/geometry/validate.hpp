#pragma once
// Mesh validation: what is wrong with a mesh, in numbers and in words.
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

/// Largest coordinate magnitude (m) validation accepts: nothing pickplan handles is a
/// million kilometres across, and beyond it areas, volumes and inertias lose all precision
/// (and overflow to Inf well before 1e300).
inline constexpr double kMaxCoordinate = 1e9;

struct MeshValidationSettings {
  /// Vertices closer than this are reported as duplicates; < 0 means 1e-7 × bounding-box
  /// diagonal; 0 disables the check (exactly identical points are merged by the loader).
  double duplicate_tolerance = -1;
  /// A triangle is degenerate if it repeats a vertex or its area is below
  /// `degenerate_area_ratio` × (longest edge)².
  double degenerate_area_ratio = 1e-12;
  /// Checked between the steps: BudgetExceeded once it passes (none by default).
  Deadline deadline;
};

struct MeshReport {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  std::size_t nonfinite_vertices = 0;     ///< NaN or Inf coordinates
  std::size_t out_of_range_vertices = 0;  ///< finite, but a coordinate beyond ±kMaxCoordinate
  std::size_t unreferenced_vertices = 0;
  std::size_t duplicate_vertices = 0;  ///< within duplicate_tolerance of another vertex
  std::size_t degenerate_triangles = 0;
  std::size_t duplicate_triangles = 0;  ///< same three vertices as an earlier triangle
  std::size_t boundary_edges = 0;       ///< used by one triangle
  std::size_t nonmanifold_edges = 0;    ///< used by three or more triangles
  std::size_t inconsistent_edges = 0;   ///< two triangles traverse it in the same direction
  std::size_t components = 0;           ///< connected through shared vertices
  std::size_t inward_components = 0;    ///< closed components with negative volume
  /// Closed 2-manifold: no boundary/non-manifold edges, and not every triangle degenerate.
  bool watertight = false;
  bool consistently_oriented = false;  ///< no inconsistent edges
  bool finite = true;                  ///< no NaN/Inf coordinates
  bool in_range = true;                ///< no coordinate beyond ±kMaxCoordinate
  /// Signed volume (divergence theorem); meaningful when watertight and oriented; NaN when
  /// not finite or not in range.
  double signed_volume = 0;
  /// True when volume, centre of mass and inertia are well defined: finite, in range,
  /// watertight, consistently oriented, positive total volume (inner cavities may face
  /// inward).
  bool solid = false;
  double duplicate_tolerance_used = 0;
  std::vector<std::string> issues;  ///< human-readable, one line each, with a fix hint
};

MeshReport validate_mesh(const TriangleMesh& mesh, const MeshValidationSettings& settings = {});

/// True if triangle f is degenerate under `area_ratio` (see MeshValidationSettings).
bool is_degenerate_triangle(const TriangleMesh& mesh, std::size_t f, double area_ratio = 1e-12);

}  // namespace pickplan::geometry
