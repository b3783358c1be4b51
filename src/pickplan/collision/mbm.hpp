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
  std::vector<double> goal;          ///< size model.dof(), in q order
  std::vector<int> goal_joints;      ///< q indices the goal constraints name (sorted)
};

/// Reads a MoveIt MotionPlanRequest YAML file for `model`: `start_state.joint_state`
/// (name/position lists) and `goal_constraints[0].joint_constraints` (joint_name/position).
/// Joints of the model that are not moving (fixed in this URDF) are ignored; moving joints the
/// goal does not name keep their start values (MoveIt's constraints bind only the joints they
/// name). A name the model does not know, a moving joint missing from the start, a goal naming
/// no moving joint, mismatched list lengths and NaN are InputErrors naming the file, line and
/// field.
MotionPlanRequest load_motion_plan_request(const std::filesystem::path& path,
                                           const robot::RobotModel& model);
MotionPlanRequest parse_motion_plan_request(std::string_view yaml, std::string_view name,
                                            const robot::RobotModel& model);

}  // namespace pickplan::collision
