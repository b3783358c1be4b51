#pragma once
// MotionBenchMaker / MoveIt problem files: PlanningScene YAML (collision objects made of
// primitives and meshes) and MotionPlanRequest YAML (joint start state and joint goal).
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/collision/scene.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::collision {

/// Reads `world.collision_objects` of a MoveIt PlanningScene YAML file. Each object's
/// `primitives[i]` (box [x y z], cylinder [height radius], sphere [radius]) is placed at
/// `pose ∘ primitive_poses[i]`, where the object `pose` is optional (identity when absent);
/// `meshes` / `mesh_poses` (vertices + triangles.vertex_indices) likewise. Positions and
/// orientations may be lists ([x, y, z], [x, y, z, w]) or maps ({x:, y:, z:(, w:)}).
/// Quaternions are normalised; a zero one is an error. Throws InputError naming the file,
/// line and field on unknown shape types, missing or malformed fields and NaN/Inf numbers.
Scene load_planning_scene(const std::filesystem::path& path);
Scene parse_planning_scene(std::string_view yaml, std::string_view name);

struct MotionPlanRequest {
  std::string group_name;
  std::string planner_id;
  double allowed_planning_time = 0;  ///< s, 0 when absent
  std::vector<double> start;         ///< size model.dof(), in q order
  std::vector<double> goal;          ///< size model.dof(), in q order; empty for pose goals
  std::vector<int> goal_joints;      ///< q indices the goal constraints name (sorted)
  /// Pose goals: goal_constraints entries each made of one position and one orientation
  /// constraint on the same link (the region's first primitive pose gives the position);
  /// the planner reaches any one. `pose_link` is that link, `pose_offset` the
  /// target_point_offset in it.
  int pose_link = -1;
  Vec3 pose_offset = Vec3::Zero();
  std::vector<Pose> pose_goals;      ///< in the robot's root frame
  /// path_constraints.orientation_constraints[0]: the link (-1: none), its orientation
  /// (root frame) and the absolute x/y/z axis tolerances (rad).
  int path_link = -1;
  Pose path_orientation = Pose::Identity();
  Vec3 path_tolerance = Vec3::Zero();
  bool has_goal() const { return !goal.empty() || !pose_goals.empty(); }
};

enum class RequestGoal { kRequired, kOptional };

/// Reads a MoveIt MotionPlanRequest YAML file for `model`: `start_state.joint_state`
/// (name/position lists) and either `goal_constraints[0].joint_constraints`
/// (joint_name/position) or pose goals: every goal_constraints entry with
/// `position_constraints[0]` (link_name, target_point_offset, constraint_region.
/// primitive_poses[0].position, header.frame_id the robot's root link or empty) and
/// `orientation_constraints[0]` (same link, orientation). `path_constraints.
/// orientation_constraints` (at most one: link_name, orientation, absolute_x_axis_tolerance,
/// absolute_y_axis_tolerance, absolute_z_axis_tolerance) is read as the path constraint.
/// With RequestGoal::kOptional the
/// goal_constraints may be absent (the goals come from elsewhere, e.g. a grasp set).
/// Joints of the model that are not moving (fixed in this URDF) are ignored; moving joints the
/// goal does not name keep their start values (MoveIt's constraints bind only the joints they
/// name). A name the model does not know, a moving joint missing from the start, a goal naming
/// no moving joint, mismatched list lengths and NaN are InputErrors naming the file, line and
/// field.
MotionPlanRequest load_motion_plan_request(const std::filesystem::path& path,
                                           const robot::RobotModel& model,
                                           RequestGoal goal = RequestGoal::kRequired);
MotionPlanRequest parse_motion_plan_request(std::string_view yaml, std::string_view name,
                                            const robot::RobotModel& model,
                                            RequestGoal goal = RequestGoal::kRequired);

}  // namespace pickplan::collision
