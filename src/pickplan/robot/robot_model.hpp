#pragma once
// RobotModel: the kinematic tree of a URDF (links, joints, limits, mimic couplings,
// collision geometry), constant after loading. RobotData: per-thread scratch (link poses).
// Algorithms are free functions: forward_kinematics(model, data, q), jacobian(...).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/rng.hpp"

namespace pickplan::robot {

using Vec3 = Eigen::Vector3d;
using Pose = Eigen::Isometry3d;

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };
std::string_view to_string(JointType t);

struct Geometry {
  /// kCapsule (a pickplan extension of URDF, `<capsule radius="" length=""/>`): the points
  /// within `radius` of the segment of `length` along z centred at the origin.
  enum class Kind { kBox, kCylinder, kSphere, kMesh, kCapsule } kind = Kind::kBox;
  Pose origin = Pose::Identity();  ///< in the link frame
  Vec3 size = Vec3::Zero();        ///< box edge lengths
  double radius = 0;               ///< cylinder, sphere
  double length = 0;               ///< cylinder, capsule (along z; capsule: without caps)
  std::filesystem::path mesh;      ///< resolved path of a mesh file
  /// The package folder a package:// mesh resolved through (UrdfLoadSettings::packages or
  /// package_path); empty for other meshes and for packages found beside the URDF.
  std::filesystem::path package_root;
  Vec3 scale = Vec3::Ones();       ///< mesh scale
  int source_line = 0;             ///< line of its <collision> in the URDF (for messages)
};

struct Link {
  std::string name;
  int parent_joint = -1;  ///< -1 for the root
  std::vector<int> child_joints;
  std::vector<Geometry> collision;
  bool has_visual = false;  ///< the URDF gives it <visual> geometry
};

struct Mimic {
  int joint = -1;  ///< the joint it follows
  double multiplier = 1;
  double offset = 0;
};

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  Pose origin = Pose::Identity();  ///< child joint frame in the parent link frame
  Vec3 axis = Vec3::UnitX();       ///< unit, in the joint frame
  bool has_position_limits = false;
  double lower = 0, upper = 0;  ///< rad or m
  double velocity = 0;          ///< rad/s or m/s, 0 = not given
  double effort = 0;
  std::optional<Mimic> mimic;
  int q_index = -1;  ///< index into q for independent moving joints, else -1
};

/// Where a joint's value comes from: value = gain · q[q] + offset; q = -1 (value = offset) for a
/// fixed joint or a mimic chain that ends at one.
struct JointDriver {
  int q = -1;  ///< index into q of the independent joint at the end of the mimic chain
  double gain = 1;
  double offset = 0;
};

class RobotModel {
 public:
  std::string name;
  std::filesystem::path source;  ///< file it was loaded from (may be empty)
  std::vector<Link> links;
  std::vector<Joint> joints;  ///< in topological order: a parent joint before its children
  int root_link = -1;
  std::vector<int> q_joints;  ///< joint index of each entry of q

  int dof() const { return static_cast<int>(q_joints.size()); }
  int find_link(std::string_view name) const;   ///< -1 if absent
  int find_joint(std::string_view name) const;  ///< -1 if absent
  /// Joint value of joint j given q (follows mimic couplings; fixed joints give 0).
  double joint_value(int j, std::span<const double> q) const;
  /// The mimic walk: the independent joint that drives joint j (itself when it has no mimic)
  /// through its whole mimic chain, with the composed gain and offset.
  JointDriver driver(int j) const;
};

/// The joints from `link` up to the root (the link's parent joint first), allocation-free:
/// `for (int j : robot::joints_to_root(model, link))`. Stop early with `break`.
class JointsToRoot {
 public:
  JointsToRoot(const RobotModel& m, int link)
      : m_(&m), first_(link >= 0 ? m.links[link].parent_joint : -1) {}
  struct Iterator {
    const RobotModel* m;
    int j;
    int operator*() const { return j; }
    Iterator& operator++() {
      j = m->links[m->joints[j].parent_link].parent_joint;
      return *this;
    }
    bool operator!=(const Iterator& o) const { return j != o.j; }
  };
  Iterator begin() const { return {m_, first_}; }
  Iterator end() const { return {m_, -1}; }

 private:
  const RobotModel* m_;
  int first_;
};
inline JointsToRoot joints_to_root(const RobotModel& m, int link) { return {m, link}; }

/// The chain walk: the joints on the path from link `ancestor` down to `link`, root → link, into
/// `out` (cleared first; no allocation once it has the capacity). True when `ancestor` lies
/// above `link`; ancestor -1 stands for the model's root, above every link. A link is not its
/// own ancestor.
bool joint_path(const RobotModel& model, int ancestor, int link, std::vector<int>& out);

struct UrdfLoadSettings {
  /// package:// name → folder, looked up first.
  std::map<std::string, std::filesystem::path> packages;
  /// Folders searched next for package NAME, as FOLDER/NAME or FOLDER itself when it is named
  /// NAME (ros_package_path() gives $ROS_PACKAGE_PATH's). Packages found in neither resolve
  /// to the URDF's own folder and then its parents (the common layout of downloaded robot
  /// descriptions).
  std::vector<std::filesystem::path> package_path;
  /// Fail when a collision mesh file does not exist (true), or keep the path (false).
  bool require_meshes = true;
};

/// The folders of $ROS_PACKAGE_PATH (':'-separated; empty entries skipped).
std::vector<std::filesystem::path> ros_package_path();

/// The folder tree a robot description's files belong to: the nearest folder above the
/// URDF holding a package.xml (its ROS package), else the URDF's own folder.
std::filesystem::path robot_folder(const std::filesystem::path& urdf);

/// Parses a URDF file. Throws InputError naming the file, line and element on bad input:
/// a folder or unreadable file, malformed XML, unknown joint type, missing or duplicate
/// links, cycles or several roots, NaN/Inf numbers, lower > upper limits, mimic of an unknown
/// joint, a package:// URI without a package name (`package://../`), missing mesh files.
RobotModel load_urdf(const std::filesystem::path& path, const UrdfLoadSettings& settings = {});
/// Same from text; `name` is used in messages, `base_dir` resolves relative mesh paths.
RobotModel parse_urdf(std::string_view xml, std::string_view name,
                      const std::filesystem::path& base_dir, const UrdfLoadSettings& settings = {});

/// A uniformly random configuration within the joint limits ([-π, π] for unlimited
/// joints), drawn from `rng`.
std::vector<double> random_configuration(const RobotModel& model, Rng& rng);

struct RobotData {
  std::vector<Pose> link_poses;    ///< base (root link) frame
  std::vector<Pose> joint_frames;  ///< joint frame (after origin, before motion), base frame
  explicit RobotData(const RobotModel& m)
      : link_poses(m.links.size(), Pose::Identity()),
        joint_frames(m.joints.size(), Pose::Identity()) {}
};

/// Link poses for joint values q (size dof()). Allocation-free.
void forward_kinematics(const RobotModel& model, RobotData& data, std::span<const double> q);

/// Geometric Jacobian (rows: linear velocity, angular velocity; base frame) of the point
/// `point_in_link` on `link`, after forward_kinematics with the same q. J is resized to
/// 6 × dof(); mimic joints add to the column of the joint they follow.
void jacobian(const RobotModel& model, const RobotData& data, int link, const Vec3& point_in_link,
              Eigen::Matrix<double, 6, Eigen::Dynamic>& J);

}  // namespace pickplan::robot
