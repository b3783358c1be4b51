#pragma once
// Bounding volumes and convex hulls of triangle meshes and point sets.
//
// - compute_aabb: axis-aligned bounds of the finite vertices.
// - compute_pca_obb: oriented box from the principal axes of the convex hull's surface.
// - convex_hull: Qhull (reentrant C API, triangulated output) wrapped as a TriangleMesh.
// Units follow the input (metres by convention).
#include <Eigen/Core>
#include <span>

#include "pickplan/geometry/mesh.hpp"

namespace pickplan::geometry {

/// Axis-aligned bounds of the finite vertices (referenced by a triangle or not; vertices with
/// a NaN or infinite coordinate are skipped). Empty box (Aabb::empty()) when there are none.
Aabb compute_aabb(const TriangleMesh& mesh);

/// Oriented bounding box. A point p is inside when |axes.col(i).dot(p - center)| <=
/// half_extents[i] for i = 0, 1, 2.
struct Obb {
  Vec3 center = Vec3::Zero();
  /// Unit axes as columns; right-handed (det = +1), sorted by decreasing half extent.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Vec3 half_extents = Vec3::Zero();

  double volume() const { return 8.0 * half_extents.prod(); }
  /// The point at box coordinates `local` (metres along each axis from the centre).
  Vec3 to_world(const Vec3& local) const { return center + axes * local; }
};

/// Oriented box from principal component analysis.
///
/// The axes are the eigenvectors of the covariance of the convex hull's *surface*, integrated
/// continuously over the hull triangles (area weighted), so the vertex density of the input
/// does not bias the axes. When the hull cannot be built (flat or degenerate input) the mesh's
/// own triangles are used instead, and when those have no area the finite vertices are used
/// as a point cloud. The extents come from projecting the finite vertices onto the axes, so
/// the box always contains every finite vertex. For symmetric shapes with repeated
/// eigenvalues (a cube, a sphere) the axes are any valid orthonormal set; the result is
/// still deterministic. PCA boxes are not minimal-volume boxes in general.
/// Throws InputError when the mesh has no finite vertex.
Obb compute_pca_obb(const TriangleMesh& mesh);

/// Convex hull of the finite vertices referenced by the mesh's triangles (of all vertices
/// when the mesh has no triangles). See the point overload for the output and the errors.
TriangleMesh convex_hull(const TriangleMesh& mesh);

/// Convex hull of a point set, computed with Qhull (options "Qt": triangulated output).
///
/// The result holds only the hull's vertices (in the order of their first appearance in
/// `points`; points inside the hull or in the interior of a hull face are dropped) and
/// triangles wound counter-clockwise seen from outside, so face normals point outward and the
/// enclosed (divergence-theorem) volume is positive. Faces with more than three vertices are
/// split into triangles.
/// Throws InputError when there are fewer than 4 points, a point is not finite, or the points
/// are coplanar or collinear (the hull has no volume); the message includes Qhull's reason.
TriangleMesh convex_hull(std::span<const Vec3> points);

}  // namespace pickplan::geometry
