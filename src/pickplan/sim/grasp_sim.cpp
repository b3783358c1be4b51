#include "pickplan/sim/grasp_sim.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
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

/// The hand root's target `t` seconds into phase `ph`, about `base` (the pose the phase moves
/// about; root_to_tcp: the TCP in the hand root's frame).
Pose phase_target(const Phase& ph, const ShakeProtocol& P, const Pose& base,
                  const Pose& root_to_tcp, double t) {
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
  return target;
}

/// The object in the closed hand: its centre of mass and orientation in the hand's frame.
struct InHand {
  Vec3 com0;
  Eigen::Matrix3d rot0;
};

/// One simulate() call: the simulation, its budget and the result being filled.
struct GraspRun {
  detail::SimCore& I;
  const Deadline& deadline;
  const double budget_s;
  const Stopwatch& clock;
  GraspSimResult r;

  GraspSimResult finish(const char* phase, std::string reason) {
    r.holds = false;
    r.failed_phase = phase;
    r.reason = std::move(reason);
    detail::record_usage(r, I, clock);
    return r;
  }
  GraspSimResult out_of_time(const char* phase) {
    r.timed_out = true;
    return finish(phase, "the simulation ran out of its " + std::to_string(budget_s) +
                             " s budget");
  }

  /// Closes until the targets are closed and the fingers stop (or the time is up); the
  /// result when that ends the run.
  std::optional<GraspSimResult> close() {
    const auto closing = I.close([&] {
      mj_step(I.m, I.d);
      ++r.steps;
      return !(r.steps % 64 == 0 && deadline.expired());
    });
    if (closing == detail::SimCore::CloseEnd::kStopped) return out_of_time("close");
    if (closing == detail::SimCore::CloseEnd::kUnstable) {
      return finish("close", "the simulation became unstable while closing");
    }
    return std::nullopt;
  }

  /// Runs phase `ph` about `base`; the result when the object slips or turns past the
  /// limits, the simulation becomes unstable or the time is up.
  std::optional<GraspSimResult> run_phase(const Phase& ph, const Pose& base,
                                          const Pose& root_to_tcp, const InHand& ref) {
    const auto& P = I.s.protocol;
    const int n = static_cast<int>(std::lround(ph.duration / I.s.timestep));
    for (int k = 1; k <= n; ++k) {
      const Pose target = phase_target(ph, P, base, root_to_tcp, k * I.s.timestep);
      write_pose(target, I.d->mocap_pos + 3 * I.mocap, I.d->mocap_quat + 4 * I.mocap);
      mj_step(I.m, I.d);
      ++r.steps;
      if (I.unstable()) return finish(ph.name, "the simulation became unstable");
      const Pose hand_now = I.hand_pose();
      const double moved = (hand_now.inverse() * I.object_com() - ref.com0).norm();
      const Eigen::AngleAxisd turned(ref.rot0.transpose() *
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
    return std::nullopt;
  }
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
  GraspRun run{I, deadline, caller.limited() ? caller.remaining_s() : I.s.budget_s, clock, {}};
  GraspSimResult& r = run.r;
  robot::RobotData fk(K);
  robot::forward_kinematics(K, fk, preshape_q);
  const Pose root_to_tcp = fk.link_poses[I.hand.palm_link] * I.hand.tcp;
  const Pose root0 = tcp_in_object * root_to_tcp.inverse();
  I.place(root0, preshape_q, Pose::Identity());
  I.set_gravity(false);

  if (auto end = run.close()) return *end;
  r.closed_q.resize(K.dof());
  for (int i = 0; i < K.dof(); ++i) r.closed_q[i] = I.d->qpos[I.joint_qpos[K.q_joints[i]]];
  const std::set<int> gripping = I.touching();
  r.fingers_gripping = static_cast<int>(gripping.size());
  if (const std::string why = detail::grip_failure(r.fingers_gripping); !why.empty())
    return run.finish("close", why);
  const Pose closed_hand = I.hand_pose();
  const InHand ref{closed_hand.inverse() * I.object_com(),
                   closed_hand.linear().transpose() * I.object_pose().linear()};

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
    if (auto end = run.run_phase(ph, base, root_to_tcp, ref)) return *end;
    if (ph.kind == Phase::kLift) base.translation().z() += P.lift_height;
  }
  const std::set<int> end = I.touching();
  r.fingers_at_end = 0;
  for (int f : gripping) r.fingers_at_end += end.count(f) ? 1 : 0;
  if (r.fingers_at_end < r.fingers_gripping) {
    return run.finish("final_hold", std::to_string(r.fingers_gripping - r.fingers_at_end) +
                                        " gripping finger(s) lost contact with the object");
  }
  r.holds = true;
  detail::record_usage(r, I, clock);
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
