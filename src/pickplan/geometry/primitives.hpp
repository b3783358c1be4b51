#pragma once
// Closed, outward-oriented, watertight meshes of analytic shapes, centred at the origin.
// Used by tests (known volumes and inertias), demos and the shape-primitive planner.
#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

/// Box with side lengths `size` (x, y, z); each face split into `n`×`n` quads (n ≥ 1).
TriangleMesh make_box(const Vec3& size, int n = 1);
/// UV sphere: `slices` ≥ 3 around z, `stacks` ≥ 2 from pole to pole; vertices on the sphere.
TriangleMesh make_uv_sphere(double radius, int slices = 32, int stacks = 16);
/// Icosphere: icosahedron subdivided `subdivisions` times; vertices on the sphere.
TriangleMesh make_icosphere(double radius, int subdivisions = 3);
/// Cylinder along z from -height/2 to +height/2, `segments` ≥ 3; rim vertices on the circle.
TriangleMesh make_cylinder(double radius, double height, int segments = 32);
/// Torus around z: tube centre radius `major`, tube radius `minor` (< major);
/// `major_segments` ≥ 3 around z, `minor_segments` ≥ 3 around the tube.
TriangleMesh make_torus(double major, double minor, int major_segments = 48,
                        int minor_segments = 24);

/// Prism: the simple polygon `outline` (x, y; either winding; no holes) extruded along z
/// from -height/2 to +height/2. Caps are triangulated by ear clipping.
TriangleMesh make_prism(const std::vector<Eigen::Vector2d>& outline, double height);
/// The demo part shipped in data/objects/bracket.stl: an L-bracket, 40 × 30 mm legs,
/// 4 mm thick, 20 mm wide (in metres).
TriangleMesh make_demo_bracket();

}  // namespace pickplan::geometry
