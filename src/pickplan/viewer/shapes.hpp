#pragma once
// Triangle lists for the viewer: collision shapes (boxes, cylinders, capsules, spheres,
// meshes) tessellated and posed, friction cones, contact markers. Flat normals (one per face).
#include "pickplan/collision/scene.hpp"
#include "pickplan/viewer/glb.hpp"

namespace pickplan::viewer {

/// `mesh` mapped through `pose`, each triangle with its own three vertices and face normal.
MeshArrays flat_arrays(const geometry::TriangleMesh& mesh,
                       const collision::Pose& pose = collision::Pose::Identity());
/// A collision shape as triangles in its owner's frame (its pose applied).
MeshArrays shape_arrays(const collision::Shape& shape);
/// A cone with its apex at `apex`, opening along unit `axis` to `radius` at `height`.
MeshArrays cone_arrays(const Eigen::Vector3d& apex, const Eigen::Vector3d& axis, double height,
                       double radius, int segments = 16);
/// `b` appended to `a`.
void append(MeshArrays& a, const MeshArrays& b);

}  // namespace pickplan::viewer
