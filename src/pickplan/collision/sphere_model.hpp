#pragma once
// Sphere models of robot links: read from a "spherized" URDF (every collision geometry a
// <sphere>), or generated from the link's collision geometry with a guaranteed
// conservative cover (see cover_shape).
#include <filesystem>
#include <vector>

#include "pickplan/collision/checker.hpp"
#include "pickplan/collision/scene.hpp"

namespace pickplan::collision {

struct Sphere {
  Vec3 center = Vec3::Zero();  ///< in the link (or owner) frame
  double radius = 0;
};

struct SphereModel {
  /// Spheres of each link of the robot model it was made for (index = link index).
  std::vector<std::vector<Sphere>> link_spheres;
  std::size_t num_spheres() const;
};

/// Spheres of a spherized URDF, matched by link name to `model`'s links (links the file
/// does not name get none). Throws InputError when the file cannot be read, names a link
/// `model` lacks, or gives a link a collision geometry other than a sphere.
SphereModel load_sphere_model(const std::filesystem::path& spherized_urdf,
                              const robot::RobotModel& model);
SphereModel sphere_model_from_robot(const robot::RobotModel& spherized,
                                    const robot::RobotModel& model);

struct SphereCoverSettings {
  /// Clusters of triangles are split until their bounding sphere is at most this big (m).
  /// Smaller: more spheres, tighter fit. A single triangle (after subdivision) may exceed it.
  double max_radius = 0.04;
  /// Mesh triangles with a longer edge are cut in halves first (m), so long thin triangles
  /// do not force large spheres.
  double max_edge = 0.02;
};

/// Spheres covering `shape` (in the frame `shape.pose` is given in), conservatively:
///  - mesh: every triangle lies entirely inside at least one sphere (its three corners do,
///    and balls are convex), so the union covers the whole surface — what FCL tests for a
///    BVHModel; a shape touching a triangle therefore touches a sphere;
///  - box, cylinder, capsule: every point of the solid lies inside a sphere (grid cells
///    meeting the solid, each covered by its circumscribed sphere); sphere: itself.
/// Radii are rounded up by 1e-9 m against floating-point error in the construction.
std::vector<Sphere> cover_shape(const Shape& shape, const SphereCoverSettings& settings = {});

/// A conservative sphere model of every body in `links` (make_robot_bodies of `model`).
SphereModel generate_sphere_model(const robot::RobotModel& model, const RobotBodies& links,
                                  const SphereCoverSettings& settings = {});

/// Smallest sphere (approximately; always enclosing) around points.
Sphere bounding_sphere(const std::vector<Vec3>& points);

}  // namespace pickplan::collision
