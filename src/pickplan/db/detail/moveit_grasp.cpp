#include "pickplan/db/detail/moveit_grasp.hpp"

#include "pickplan/db/json_pieces.hpp"

namespace pickplan::db::detail {
namespace {

using nlohmann::json;

json header(const std::string& frame_id) {
  return {{"stamp", {{"sec", 0}, {"nanosec", 0}}}, {"frame_id", frame_id}};
}

// JointTrajectory with one point: the hand's independent joints (q order), then the mimic
// joints the mount names, each under the robot's name when the mount maps it. When the stored
// values do not fit the hand's joints (its file changed since), the values as stored under the
// stored joint names (joint_i when those do not fit either).
json posture(const StoredGrasp& s, const hand::HandModel& hand, const std::vector<double>& q) {
  const auto& K = hand.kinematics;
  std::vector<std::string> names;
  std::vector<double> values;
  const auto point = [&] {
    return json{{"header", header("")},
                {"joint_names", names},
                {"points", json::array({{{"positions", values},
                                         {"velocities", json::array()},
                                         {"accelerations", json::array()},
                                         {"effort", json::array()},
                                         {"time_from_start", {{"sec", 0}, {"nanosec", 0}}}}})}};
  };
  if (static_cast<int>(q.size()) != hand.dof()) {
    names = s.joint_names;
    if (names.size() != q.size()) {
      names.clear();
      for (std::size_t i = 0; i < q.size(); ++i) names.push_back("joint_" + std::to_string(i));
    }
    values = q;
    return point();
  }
  const auto robot_name = [&](const std::string& n) {
    const auto it = hand.mount.joints.find(n);
    return it == hand.mount.joints.end() ? n : it->second;
  };
  for (const int j : K.q_joints) {
    names.push_back(robot_name(K.joints[j].name));
    values.push_back(K.joint_value(j, q));
  }
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    const auto& J = K.joints[j];
    if (J.mimic && hand.mount.joints.contains(J.name)) {
      names.push_back(robot_name(J.name));
      values.push_back(K.joint_value(static_cast<int>(j), q));
    }
  }
  return point();
}

json motion(const json& head, const Eigen::Vector3d& direction, const MoveItGraspOptions& o) {
  return {{"direction", {{"header", head}, {"vector", xyz_json(direction)}}},
          {"desired_distance", o.approach_distance},
          {"min_distance", o.min_distance}};
}

}  // namespace

Eigen::Isometry3d parent_link_pose(const hand::HandModel& hand, const Eigen::Isometry3d& tcp) {
  return tcp * hand.tcp.inverse() * hand.mount.pose;
}

json moveit_grasp(const StoredGrasp& s, const hand::HandModel& hand,
                  const MoveItGraspOptions& o) {
  const auto& g = s.grasp;
  const std::string frame = o.object_name.empty() ? s.object_name : o.object_name;
  const json head = header(frame);
  const Eigen::Vector3d a = g.approach.normalized();
  const std::string parent = hand.mount.parent_link.empty()
                                 ? hand.kinematics.links[hand.palm_link].name
                                 : hand.mount.parent_link;
  return {{"id", "pickplan-" + std::to_string(g.id)},
          {"grasp_pose", {{"header", head}, {"pose", pose_json(parent_link_pose(hand, g.pose))}}},
          {"pre_grasp_posture", posture(s, hand, g.preshape_q)},
          {"grasp_posture", posture(s, hand, g.final_q)},
          {"pre_grasp_approach", motion(head, a, o)},
          {"post_grasp_retreat", motion(head, -a, o)},
          {"post_place_retreat", motion(head, -a, o)},
          {"grasp_quality", number_or_null(g.quality.epsilon)},
          {"max_contact_force", o.max_contact_force},
          {"allowed_touch_objects", json::array({frame})},
          {"pickplan",
           {{"db_id", g.id},
            {"object", s.object_name},
            {"object_hash", s.object_hash},
            {"hand", g.hand},
            {"parent_link", parent},
            {"tcp_pose", pose_json(g.pose)},
            {"grasp_type", g.grasp_type},
            {"start_point_m", vec_json(g.start_point)},
            {"roll_rad", g.roll},
            {"preshape", g.preshape},
            {"contacts", contacts_json(g.contacts, link_names(hand))},
            {"force_closure", g.quality.force_closure},
            {"epsilon", number_or_null(g.quality.epsilon)},
            {"norm", g.quality.norm},
            {"volume", number_or_null(g.quality.volume)},
            {"robust_epsilon", number_or_null(g.quality.robust_epsilon)},
            {"planner", g.planner},
            {"planner_settings", json_or_text(g.planner_settings)},
            {"seed", g.seed},
            {"run", s.run_id},
            {"candidate_index", g.candidate_index}}}};
}

}  // namespace pickplan::db::detail
