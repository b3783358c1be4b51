#pragma once
// Collision scenes: primitive and mesh shapes with poses, grouped into named objects, plus
// objects attached to a robot link (a grasped part that moves with the hand), and the
// allowed-collision matrix of robot link pairs that are never checked.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pickplan/geometry/mesh.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::collision {

using Vec3 = Eigen::Vector3d;
using Pose = Eigen::Isometry3d;

/// One solid shape. Boxes are centred on their frame; cylinders and capsules are centred and
/// run along their frame's z axis. Meshes are surfaces (as in FCL): a collision means a
/// triangle touches the other shape, not that the other shape lies inside the mesh.
struct Shape {
  enum class Kind { kBox, kCylinder, kCapsule, kSphere, kMesh };
  Kind kind = Kind::kBox;
  Pose pose = Pose::Identity();  ///< shape frame in the owner's frame (world or link)
  Vec3 size = Vec3::Zero();      ///< box: full edge lengths (m)
  double radius = 0;             ///< cylinder, capsule, sphere (m)
  double length = 0;             ///< cylinder: height; capsule: length of the axis segment (m)
  std::shared_ptr<const geometry::TriangleMesh> mesh;  ///< kMesh, in the shape frame (m)

  static Shape box(const Vec3& size, const Pose& pose = Pose::Identity());
  static Shape cylinder(double radius, double length, const Pose& pose = Pose::Identity());
  static Shape capsule(double radius, double length, const Pose& pose = Pose::Identity());
  static Shape sphere(double radius, const Pose& pose = Pose::Identity());
  static Shape triangle_mesh(std::shared_ptr<const geometry::TriangleMesh> mesh,
                             const Pose& pose = Pose::Identity());
};

std::string_view to_string(Shape::Kind k);

/// Throws InputError("<where>: ...") when a dimension is negative or not finite, the pose is
/// not a finite rigid transform, or a mesh shape has no mesh / non-finite vertices.
void validate(const Shape& shape, std::string_view where);

/// A static obstacle: shapes with poses in the world (robot base) frame.
struct SceneObject {
  std::string name;
  std::vector<Shape> shapes;
};

/// A shape group fixed to a robot link; shape poses are in that link's frame. It is checked
/// against the environment and against every robot link except `link` and `touch_links`.
struct AttachedObject {
  std::string name;
  int link = -1;
  std::vector<Shape> shapes;
  std::vector<int> touch_links;
};

struct Scene {
  std::vector<SceneObject> objects;
  std::vector<AttachedObject> attached;

  /// Index of the object named `name`, or -1.
  int find_object(std::string_view name) const;
  std::size_t num_shapes() const;
};

/// Link index pairs whose collisions are not checked (SRDF `disable_collisions`).
/// Symmetric; pairs are stored with the smaller index first.
class AllowedCollisionMatrix {
 public:
  void allow(int link_a, int link_b);
  bool allowed(int link_a, int link_b) const;
  const std::set<std::pair<int, int>>& pairs() const { return pairs_; }
  std::size_t size() const { return pairs_.size(); }

  /// From link names; throws InputError naming the pair when a link is not in `model`.
  static AllowedCollisionMatrix from_names(
      const robot::RobotModel& model,
      const std::vector<std::pair<std::string, std::string>>& names);

 private:
  std::set<std::pair<int, int>> pairs_;
};

/// Pairs of links joined by a joint, where links without collision geometry are skipped over
/// (panda_link7 – panda_link8 (none) – panda_hand makes panda_link7/panda_hand adjacent).
/// Smaller index first, sorted. Both checkers never check these pairs.
std::vector<std::pair<int, int>> adjacent_link_pairs(const robot::RobotModel& model);

}  // namespace pickplan::collision
