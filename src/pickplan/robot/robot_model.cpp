#include "pickplan/robot/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pickplan::robot {

std::string_view to_string(JointType t) {
  switch (t) {
    case JointType::kFixed:
      return "fixed";
    case JointType::kRevolute:
      return "revolute";
    case JointType::kContinuous:
      return "continuous";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "?";
}

bool joint_path(const RobotModel& model, int ancestor, int link, std::vector<int>& out) {
  out.clear();
  for (const int j : joints_to_root(model, link)) {
    out.push_back(j);
    if (model.joints[j].parent_link == ancestor) {
      std::reverse(out.begin(), out.end());
      return true;
    }
  }
  std::reverse(out.begin(), out.end());
  return ancestor < 0;
}

int RobotModel::find_link(std::string_view n) const {
  for (std::size_t i = 0; i < links.size(); ++i) {
    if (links[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

int RobotModel::find_joint(std::string_view n) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

double RobotModel::joint_value(int j, std::span<const double> q) const {
  const Joint& J = joints[j];
  if (J.type == JointType::kFixed) return 0;
  if (!J.mimic) return J.q_index >= 0 ? q[J.q_index] : 0.0;
  const JointDriver d = driver(j);
  return d.q >= 0 ? d.gain * q[d.q] + d.offset : d.offset;
}

JointDriver RobotModel::driver(int j) const {
  JointDriver d;
  if (joints[j].type == JointType::kFixed) return d;
  // value_j = m · value_k + o for each hop j → k: composed as gain · value + offset.
  d.offset = -0.0;  // so that one hop gives exactly (m, o), -0.0 included
  int k = j;
  while (joints[k].mimic) {
    const Mimic& mi = *joints[k].mimic;
    d.offset = d.gain * mi.offset + d.offset;
    d.gain *= mi.multiplier;
    k = mi.joint;
  }
  if (!joints[j].mimic) d.offset = 0;
  if (joints[k].type != JointType::kFixed) d.q = joints[k].q_index;
  return d;
}

std::vector<double> random_configuration(const RobotModel& model, Rng& rng) {
  std::vector<double> q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints[model.q_joints[i]];
    q[i] = j.has_position_limits ? rng.uniform(j.lower, j.upper)
                                 : rng.uniform(-std::numbers::pi, std::numbers::pi);
  }
  return q;
}

void forward_kinematics(const RobotModel& model, RobotData& data, std::span<const double> q) {
  data.link_poses[model.root_link].setIdentity();
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    const Joint& J = model.joints[j];
    const Pose frame = data.link_poses[J.parent_link] * J.origin;
    data.joint_frames[j] = frame;
    Pose motion = Pose::Identity();
    switch (J.type) {
      case JointType::kRevolute:
      case JointType::kContinuous:
        motion.linear() =
            Eigen::AngleAxisd(model.joint_value(static_cast<int>(j), q), J.axis).toRotationMatrix();
        break;
      case JointType::kPrismatic:
        motion.translation() = model.joint_value(static_cast<int>(j), q) * J.axis;
        break;
      case JointType::kFixed:
        break;
    }
    data.link_poses[J.child_link] = frame * motion;
  }
}

void jacobian(const RobotModel& model, const RobotData& data, int link, const Vec3& point_in_link,
              Eigen::Matrix<double, 6, Eigen::Dynamic>& J) {
  J.setZero(6, model.dof());
  const Vec3 p = data.link_poses[link] * point_in_link;
  for (const int j : joints_to_root(model, link)) {
    const Joint& jt = model.joints[j];
    const JointDriver d = model.driver(j);
    const int col = d.q;
    const double gain = d.gain;
    if (col >= 0) {
      const Vec3 axis = data.joint_frames[j].linear() * jt.axis;
      if (jt.type == JointType::kPrismatic) {
        J.block<3, 1>(0, col) += gain * axis;
      } else {
        const Vec3 o = data.joint_frames[j].translation();
        J.block<3, 1>(0, col) += gain * axis.cross(p - o);
        J.block<3, 1>(3, col) += gain * axis;
      }
    }
  }
}

}  // namespace pickplan::robot
