#pragma once
// What `pickplan view` shows, as one glTF scene: the object, grasps as hand ghosts coloured by
// ε with their contacts and friction cones, a robot posed or moving along a trajectory, and
// the obstacles of a collision scene. The per-grasp numbers the page prints travel in the
// scene's `extras` (format: docs/viewer.md).
#include <array>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pickplan/collision/scene.hpp"
#include "pickplan/hand/closing.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "pickplan/robot/trajectory.hpp"

namespace pickplan::viewer {

/// One grasp to draw: the hand's TCP at `pose` (object frame) with joint values `q`.
struct ViewGrasp {
  long index = 0;  ///< its number in the input (file position or database id)
  robot::Pose pose = robot::Pose::Identity();
  std::vector<double> q;  ///< hand joints (the closed hand when known, else the preshape)
  double epsilon = std::numeric_limits<double>::quiet_NaN();  ///< NaN: not computed
  bool force_closure = false;
  std::vector<hand::HandContact> contacts;            ///< object frame, normals into the object
  nlohmann::json numbers = nlohmann::json::object();  ///< shown as is beside ε in the page
};

struct ViewContent {
  std::string title;
  std::string object_name;
  const geometry::TriangleMesh* object = nullptr;     ///< metres, object frame
  robot::Pose object_pose = robot::Pose::Identity();  ///< the object in the world frame
  const hand::HandModel* hand = nullptr;              ///< required when there are grasps
  std::vector<ViewGrasp> grasps;
  const robot::RobotModel* robot = nullptr;            ///< its root link at the world origin
  std::vector<double> q;                               ///< robot joints, size dof()
  const robot::JointTrajectory* trajectory = nullptr;  ///< animates the robot from `q`
  const collision::Scene* scene = nullptr;             ///< obstacles, world frame
};

/// The colour of a grasp of quality `epsilon` when the best shown has `epsilon_max`: a ramp
/// from red (ε = 0) over yellow to green (ε = epsilon_max); NaN ε is grey. sRGB, 0 ... 1.
std::array<float, 3> epsilon_color(double epsilon, double epsilon_max);
/// "#rrggbb" of an sRGB colour.
std::string hex_color(const std::array<float, 3>& srgb);

/// The largest distance between two contacts (m): a parallel gripper's grasp width; NaN with
/// fewer than two contacts.
double contact_span(const std::vector<hand::HandContact>& contacts);

/// The scene as GLB bytes. InputError when a grasp's q does not fit the hand, `q` the robot,
/// or the trajectory names a joint the robot lacks.
std::string build_view_glb(const ViewContent& content);

}  // namespace pickplan::viewer
