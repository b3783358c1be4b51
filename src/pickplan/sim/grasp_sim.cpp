#include "pickplan/sim/grasp_sim.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <set>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/log.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/sim/detail/sim_core.hpp"

namespace pickplan::sim {
namespace {

using detail::write_pose;

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

/// One stretch of the protocol after closing: the hand's offset from its closed pose.
struct Phase {
  const char* name;
  double duration;
  enum Kind { kLift, kHold, kShake, kTwist } kind;
  int axis = 0;
};

}  // namespace

struct GraspSimulator::Impl : detail::SimCore {
  using SimCore::SimCore;
};

GraspSimulator::GraspSimulator(const hand::HandModel& hand, const SimObject& object,
                               std::vector<Fixture> fixtures, const SimSettings& settings)
    : impl_(std::make_unique<Impl>(hand, object, fixtures, settings)) {}

GraspSimulator::~GraspSimulator() = default;

const geometry::ConvexDecomposition& GraspSimulator::decomposition() const {
  return impl_->decomposition;
}
double GraspSimulator::object_mass() const { return impl_->mass.mass; }
const std::string& GraspSimulator::mjcf() const { return impl_->xml; }

GraspSimResult GraspSimulator::simulate(const Pose& tcp_in_object,
                                        std::span<const double> preshape_q,
                                        const Deadline& caller) {
  Impl& I = *impl_;
  const auto& K = I.hand.kinematics;
  if (static_cast<int>(preshape_q.size()) != K.dof()) {
    throw InputError("simulation: the preshape has " + std::to_string(preshape_q.size()) +
                     " joint values but hand '" + I.hand.name + "' has " +
                     std::to_string(K.dof()));
  }
  Stopwatch clock;
  const Deadline deadline = caller.limited() ? caller : Deadline(I.s.budget_s);
  const double budget_s = caller.limited() ? caller.remaining_s() : I.s.budget_s;
  GraspSimResult r;
  robot::RobotData fk(K);
  robot::forward_kinematics(K, fk, preshape_q);
  const Pose root_to_tcp = fk.link_poses[I.hand.palm_link] * I.hand.tcp;
  const Pose root0 = tcp_in_object * root_to_tcp.inverse();
  I.place(root0, preshape_q, Pose::Identity());
  I.set_gravity(false);

  auto finish = [&](const char* phase, std::string reason) {
    r.holds = false;
    r.failed_phase = phase;
    r.reason = std::move(reason);
    r.sim_time_s = I.d->time;
    r.max_contacts = I.d->maxuse_con;
    r.max_constraints = I.d->maxuse_efc;
    r.time_s = clock.seconds();
    return r;
  };
  auto out_of_time = [&](const char* phase) {
    r.timed_out = true;
    return finish(phase, "the simulation ran out of its " + std::to_string(budget_s) +
                             " s budget");
  };

  // Close until the targets are closed and the fingers stop (or the time is up).
  const auto closing = I.close([&] {
    mj_step(I.m, I.d);
    ++r.steps;
    return !(r.steps % 64 == 0 && deadline.expired());
  });
  if (closing == detail::SimCore::CloseEnd::kStopped) return out_of_time("close");
  if (closing == detail::SimCore::CloseEnd::kUnstable) {
    return finish("close", "the simulation became unstable while closing");
  }
  r.closed_q.resize(K.dof());
  for (int i = 0; i < K.dof(); ++i) r.closed_q[i] = I.d->qpos[I.joint_qpos[K.q_joints[i]]];
  const std::set<int> gripping = I.touching();
  r.fingers_gripping = static_cast<int>(gripping.size());
  if (r.fingers_gripping < 2) {
    return finish("close", std::to_string(r.fingers_gripping) +
                               " finger(s) touch the object after closing; a grasp needs two");
  }
  const Pose closed_hand = I.hand_pose();
  const Vec3 com0 = closed_hand.inverse() * I.object_com();
  const Eigen::Matrix3d rot0 = closed_hand.linear().transpose() * I.object_pose().linear();

  // Lift and shake with gravity on.
  I.set_gravity(true);
  const auto& P = I.s.protocol;
  const Phase phases[] = {{"lift", P.lift_time, Phase::kLift},
                          {"hold", P.hold_time, Phase::kHold},
                          {"shake_x", P.shake_time, Phase::kShake, 0},
                          {"shake_y", P.shake_time, Phase::kShake, 1},
                          {"shake_z", P.shake_time, Phase::kShake, 2},
                          {"twist", P.twist_time, Phase::kTwist},
                          {"final_hold", P.final_hold_time, Phase::kHold}};
  Pose base = closed_hand;  // hand root pose the current phase moves about
  base.linear() = root0.linear();
  base.translation() = root0.translation();
  for (const Phase& ph : phases) {
    const int n = static_cast<int>(std::lround(ph.duration / I.s.timestep));
    for (int k = 1; k <= n; ++k) {
      const double t = k * I.s.timestep;
      Pose target = base;
      const double wave = std::sin(2 * M_PI * P.shake_frequency * t);
      switch (ph.kind) {
        case Phase::kLift:
          target.translation().z() += P.lift_height * min_jerk(t / ph.duration);
          break;
        case Phase::kHold:
          break;
        case Phase::kShake:
          target.translation()[ph.axis] += P.shake_amplitude * wave;
          break;
        case Phase::kTwist: {
          const Pose tcp = base * root_to_tcp;
          const Pose turn(Eigen::AngleAxisd(P.twist_amplitude * wave, Vec3::UnitZ()));
          target = tcp * turn * tcp.inverse() * base;
          break;
        }
      }
      write_pose(target, I.d->mocap_pos + 3 * I.mocap, I.d->mocap_quat + 4 * I.mocap);
      mj_step(I.m, I.d);
      ++r.steps;
      if (I.unstable()) return finish(ph.name, "the simulation became unstable");
      const Pose hand_now = I.hand_pose();
      const double moved = (hand_now.inverse() * I.object_com() - com0).norm();
      const Eigen::AngleAxisd turned(rot0.transpose() *
                                     (hand_now.linear().transpose() * I.object_pose().linear()));
      r.max_translation = std::max(r.max_translation, moved);
      r.max_rotation = std::max(r.max_rotation, std::abs(turned.angle()));
      if (moved > I.s.max_translation) {
        return finish(ph.name, "the object slipped " + std::to_string(moved * 1000) +
                                   " mm in the hand (limit " +
                                   std::to_string(I.s.max_translation * 1000) + " mm)");
      }
      if (std::abs(turned.angle()) > I.s.max_rotation) {
        return finish(ph.name, "the object turned " +
                                   std::to_string(std::abs(turned.angle()) * 180 / M_PI) +
                                   "° in the hand (limit " +
                                   std::to_string(I.s.max_rotation * 180 / M_PI) + "°)");
      }
      if (r.steps % 64 == 0 && deadline.expired()) return out_of_time(ph.name);
    }
    if (ph.kind == Phase::kLift) base.translation().z() += P.lift_height;
  }
  const std::set<int> end = I.touching();
  r.fingers_at_end = 0;
  for (int f : gripping) r.fingers_at_end += end.count(f) ? 1 : 0;
  if (r.fingers_at_end < r.fingers_gripping) {
    return finish("final_hold", std::to_string(r.fingers_gripping - r.fingers_at_end) +
                                    " gripping finger(s) lost contact with the object");
  }
  r.holds = true;
  r.sim_time_s = I.d->time;
  r.max_contacts = I.d->maxuse_con;
  r.max_constraints = I.d->maxuse_efc;
  r.time_s = clock.seconds();
  return r;
}

double GraspSimulator::rest_drift(double seconds, const Pose& object_pose) {
  Impl& I = *impl_;
  const auto& K = I.hand.kinematics;
  std::vector<double> q(K.dof(), 0.0);
  for (int i = 0; i < K.dof(); ++i) {
    const auto& J = K.joints[K.q_joints[i]];
    q[i] = J.has_position_limits ? std::clamp(0.0, J.lower, J.upper) : 0.0;
  }
  Pose away = Pose::Identity();
  away.translation() = Vec3(0, 0, 100.0);
  I.place(away, q, object_pose);
  I.set_gravity(true);
  const Vec3 start = I.object_com();
  const int n = static_cast<int>(std::lround(seconds / I.s.timestep));
  for (int k = 0; k < n; ++k) mj_step(I.m, I.d);
  return (I.object_com() - start).norm();
}

}  // namespace pickplan::sim
