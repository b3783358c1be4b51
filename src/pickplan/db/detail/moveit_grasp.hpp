#pragma once
// export_grasps' json format: stored grasps as moveit_msgs/Grasp-shaped JSON, in the frames
// and joint names of the robot the hand is mounted on (the hand file's `mount:`).
#include <nlohmann/json.hpp>
#include <string>

#include "pickplan/db/grasp_db.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::db::detail {

struct MoveItGraspOptions {
  std::string object_name;  ///< header.frame_id and allowed_touch_objects; empty: the stored name
  double approach_distance = 0.10;
  double min_distance = 0.05;
  double max_contact_force = 0;
};

/// The end-effector parent link's pose for a TCP pose (both in the object frame): the hand's
/// mount.parent_link, or its palm link when the hand file has no mount.
Eigen::Isometry3d parent_link_pose(const hand::HandModel& hand, const Eigen::Isometry3d& tcp);

/// One grasp.
nlohmann::json moveit_grasp(const StoredGrasp& s, const hand::HandModel& hand,
                            const MoveItGraspOptions& o);

}  // namespace pickplan::db::detail
