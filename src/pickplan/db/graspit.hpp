#pragma once
// GraspIt! world files (XML): one graspable body and one hand ("robot") at a pose, with the
// hand's joint values — what GraspIt! opens with File → Open World.
//
//   <world>
//     <graspableBody>
//       <filename>/parts/bracket.stl</filename>
//       <transform><fullTransform>(1 0 0 0)[0 0 0]</fullTransform></transform>
//     </graspableBody>
//     <robot>
//       <filename>models/robots/franka_hand/franka_hand.xml</filename>
//       <dofValues>10.1 </dofValues>
//       <transform><fullTransform>(qw qx qy qz)[x y z]</fullTransform></transform>
//     </robot>
//   </world>
//
// GraspIt! lengths are millimetres: translations and prismatic joint values are written in
// mm and read back in metres; revolute joint values are radians.
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace pickplan::db {

struct GraspitWorld {
  std::string object_file{};
  Eigen::Isometry3d object_pose = Eigen::Isometry3d::Identity();  ///< in the world, metres
  std::string robot_file{};
  /// Joint values as GraspIt! writes them: radians, and millimetres for prismatic joints.
  std::vector<double> dof_values{};
  Eigen::Isometry3d robot_pose = Eigen::Isometry3d::Identity();  ///< the hand's base in the world, m
};

/// The world file's XML text.
std::string write_graspit_world(const GraspitWorld& w);

/// Parses a world file's text (`where` names it in messages). Throws InputError for XML that
/// is not a GraspIt! world, a missing graspableBody or robot, or a transform that is not
/// `<fullTransform>(qw qx qy qz)[x y z]</fullTransform>` with a unit quaternion.
GraspitWorld parse_graspit_world(const std::string& xml, const std::string& where);

}  // namespace pickplan::db
