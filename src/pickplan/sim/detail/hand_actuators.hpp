#pragma once
// Which hand joints the simulation drives and how: the model writer declares the actuators,
// the simulator sets their controls; both read this one list.
#include <algorithm>
#include <cmath>
#include <vector>

#include "pickplan/hand/hand_model.hpp"

namespace pickplan::sim::detail {

/// A position servo with a force limit (MuJoCo general actuator: force = kp (ctrl − q) − kv q̇,
/// clipped to ±effort), as gripper drives are: a closing joint's target runs toward its
/// closed limit at the joint's rated speed and the servo saturates at the rated force once the
/// finger rests on the object (its target `lag` beyond); other joints hold the preshape.
/// Reflected drive inertia (armature) keeps the explicit servo stable at the 2 ms timestep.
struct HandActuator {
  int joint = -1;        ///< hand joint index (actuator "ha<joint>", joint "hj<joint>")
  bool closing = false;  ///< the target moves toward closing; else it holds the preshape
  double effort = 0;     ///< N or N·m: the force limit (the hand's rated grip force)
  /// Closing joints: +1 when closing increases the joint value, -1 when it decreases it.
  double closing_sign = 1;
  double speed = 0;  ///< m/s or rad/s the closing target moves at
  double closed = 0;  ///< joint value at the closed end of its range
  double kp = 0, kv = 0, armature = 0;
  int q_index = -1;  ///< holding servos: entry of the hand's q they hold
};

/// Every closing joint and each mimic follower of one gets a closing servo with its own URDF
/// effort (the follower's own, else its leader's, else `default_effort`) and speed (else
/// 0.1 m/s or 1 rad/s); every other independent moving joint a holding servo. Mimic followers
/// of held joints follow through their equality constraint.
inline std::vector<HandActuator> hand_actuators(const hand::HandModel& hand,
                                                double default_effort) {
  // The servo gains assume the 2 ms (or shorter) timestep SimSettings allows.
  const auto& K = hand.kinematics;
  std::vector<HandActuator> out;
  for (std::size_t j = 0; j < K.joints.size(); ++j) {
    const auto& J = K.joints[j];
    if (J.type == robot::JointType::kFixed) continue;
    const robot::JointDriver d = K.driver(static_cast<int>(j));
    const int q = d.q;
    const int lead = q >= 0 ? K.q_joints[q] : static_cast<int>(j);
    const hand::ClosingJoint* closing = nullptr;
    for (const auto& c : hand.closing) {
      if (c.q_index == q) closing = &c;
    }
    HandActuator a;
    a.joint = static_cast<int>(j);
    a.effort = J.effort > 0 ? J.effort : (K.joints[lead].effort > 0 ? K.joints[lead].effort
                                                                    : default_effort);
    const bool slide = J.type == robot::JointType::kPrismatic;
    const double lag = slide ? 0.005 : 0.05;  // m or rad past contact at full force
    a.armature = slide ? 0.1 : 0.001;         // kg or kg·m²
    a.kp = a.effort / lag;
    a.kv = std::min(1.4 * std::sqrt(a.kp * a.armature), 0.8 * a.armature / 0.002);
    const double v = J.velocity > 0 ? J.velocity : K.joints[lead].velocity;
    a.speed = v > 0 ? v : (slide ? 0.1 : 1.0);
    if (closing != nullptr) {
      a.closing = true;
      a.closing_sign = (closing->direction * d.gain) >= 0 ? 1.0 : -1.0;
      if (J.has_position_limits) {
        a.closed = a.closing_sign > 0 ? J.upper : J.lower;
      } else {
        a.closed = a.closing_sign * M_PI;
      }
    } else if (!J.mimic) {
      a.q_index = q;
    } else {
      continue;
    }
    out.push_back(a);
  }
  return out;
}

}  // namespace pickplan::sim::detail
