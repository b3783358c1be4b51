#pragma once
// `pickplan robot check`: what is wrong with a URDF (and its SRDF), as a user needs to hear it —
// missing or unreadable collision meshes, millimetres read as metres, joints without limits,
// links that move without collision geometry, SRDF names that are not in the URDF.
#include <string>
#include <vector>

#include "pickplan/robot/robot_model.hpp"

namespace pickplan::robot {

struct RobotCheck {
  /// The report as `pickplan robot check --json` prints it (docs/robot.md): robot, file, dof,
  /// links, joints, root, frames, missing_meshes, unreadable_meshes, issues, warnings, srdf.
  std::string json;
  std::vector<std::string> issues;    ///< everything found (errors included)
  std::vector<std::string> errors;    ///< of which the bad input (missing meshes, SRDF names)
  std::vector<std::string> warnings;  ///< meshes outside the robot's folder
  bool bad_input = false;             ///< errors that make the robot unusable (CLI exit 2)
};

/// Loads `urdf` (meshes not required: missing ones are reported) and `srdf` (empty: none) and
/// checks them. Throws InputError for a URDF or SRDF that cannot be parsed at all.
RobotCheck check_robot(const std::string& urdf, const std::string& srdf, UrdfLoadSettings settings);

}  // namespace pickplan::robot
