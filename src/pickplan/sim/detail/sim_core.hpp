#pragma once
// The MuJoCo side of the simulators (private to sim/): a compiled model of the hand (free-
// floating, or mounted on an arm), one free object and fixtures, with the lookups, state
// setters and measurements GraspSimulator and PickSimulator share.
#include <mujoco/mujoco.h>

#include <functional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/sim/detail/hand_actuators.hpp"
#include "pickplan/sim/detail/mjcf.hpp"
#include "pickplan/sim/grasp_sim.hpp"

namespace pickplan::sim::detail {

Pose pose_from(const mjtNum* pos, const mjtNum* mat);
void write_pose(const Pose& p, mjtNum* pos, mjtNum* quat);

struct SimCore {
  hand::HandModel hand;
  SimSettings s;
  geometry::ConvexDecomposition decomposition;
  geometry::MassProperties mass;
  std::string xml;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int root_body = -1, object_body = -1, mocap = -1;  ///< mocap: -1 when mounted on an arm
  int hand_qpos = -1, object_qpos = -1;              ///< hand_qpos: -1 when mounted
  std::vector<int> joint_qpos, joint_dof;  ///< per hand joint (-1: fixed)
  std::vector<int> finger_of_body;         ///< per MuJoCo body: hand finger index, -1 none
  int num_fingers = 0;
  std::vector<HandActuator> actuators;
  std::vector<int> actuator_id;
  std::vector<double> start_q;  ///< per actuator: its joint's value in the preshape
  // Arm (ArmMount given): per arm joint its qpos / dof address and servo id (-1: none).
  std::vector<int> arm_qpos, arm_dof, arm_actuator;

  /// Decomposes the object, writes and compiles the model. Throws InputError.
  SimCore(const hand::HandModel& hand, const SimObject& object,
          const std::vector<Fixture>& fixtures, const SimSettings& settings,
          const ArmMount* arm = nullptr);
  ~SimCore();
  SimCore(const SimCore&) = delete;
  SimCore& operator=(const SimCore&) = delete;

  /// Fingers touching the object now.
  std::set<int> touching() const;
  Pose hand_pose() const { return pose_from(d->xpos + 3 * root_body, d->xmat + 9 * root_body); }
  Pose object_pose() const {
    return pose_from(d->xpos + 3 * object_body, d->xmat + 9 * object_body);
  }
  Vec3 object_com() const {
    const mjtNum* c = d->xipos + 3 * object_body;
    return Vec3(c[0], c[1], c[2]);
  }
  void set_gravity(bool on);
  /// Noslip post-processing on (SimSettings::noslip_iterations) or off.
  void set_noslip(bool on) { m->opt.noslip_iterations = on ? s.noslip_iterations : 0; }
  bool unstable() const;
  /// Resets the state: the hand's joints at q, its root at `root` (free-floating hands), the
  /// object at `object` (awake), noslip iterations as the settings say.
  void place(const Pose& root, std::span<const double> q, const Pose& object);
  /// Moves the closing servos' targets `t` seconds into the closing; true once every target
  /// has reached its closed limit.
  bool close_fingers(double t);
  double max_finger_speed() const;
  enum class CloseEnd { kSettled, kTimeUp, kStopped, kUnstable };
  /// Closes the hand: the servo targets run to their closed limits while `step` advances the
  /// physics one step (returning false stops, e.g. for a budget), until the targets are closed
  /// and the fingers have been still for 25 steps, or protocol.max_close_time.
  CloseEnd close(const std::function<bool()>& step);
  /// Arm joint values (by arm joint index; fixed joints ignored) into qpos and the servo targets.
  void set_arm(std::span<const double> joint_values, bool also_state);
  /// Cancels gravity and velocity-product forces on the arm (applied forces = last bias).
  void compensate_arm();

  /// The resting object asleep, as physics engines put resting bodies to sleep: it meets only
  /// the hand and arm (no contacts with its support or the fixtures) and its state is held
  /// where it fell asleep (pose, zero velocity, the solver's warm start), so a step costs what
  /// the arm costs. Call after a step has computed the positions (mj_forward or mj_step). Only
  /// an object at rest falls asleep (below kRestSpeed and kRestTurnRate: over a 5 s approach
  /// it would drift less than the 5 mm / 5° a push may move it); false: it stays awake.
  bool sleep_object();
  static constexpr double kRestSpeed = 1e-3;     ///< m/s
  static constexpr double kRestTurnRate = 0.01;  ///< rad/s
  /// While asleep, before each step: remembers the state.
  void before_step();
  /// After each step: true when the step stands (awake; or asleep and untouched, the object's
  /// state held); false when the hand or arm touched the sleeping object in it: the state is
  /// back to before the step and the object awake, so the step is taken again in full.
  bool after_step();
  bool object_asleep() const { return asleep_; }
  /// Its contacts back (no-op when awake).
  void wake_object();

 private:
  void compile();

  bool asleep_ = false;
  std::vector<int> object_geoms_;                       ///< found by compile()
  std::vector<int> saved_contype_, saved_conaffinity_;  ///< per object geom, while asleep
  std::vector<mjtNum> held_qpos_, held_warmstart_;      ///< the object's, while asleep
  struct State {
    mjtNum time = 0;
    std::vector<mjtNum> qpos, qvel, act, warmstart;
  } before_;  ///< before the step under way, while asleep
};

/// The end-of-run measurements both simulators report: simulated time, the most contacts and
/// constraint rows MuJoCo used, and the wall time on `clock`.
template <class Result>
void record_usage(Result& r, const SimCore& core, const Stopwatch& clock) {
  r.sim_time_s = core.d->time;
  r.max_contacts = core.d->maxuse_con;
  r.max_constraints = core.d->maxuse_efc;
  r.time_s = clock.seconds();
}

/// Why a closed hand cannot hold ("" when at least two fingers touch the object).
inline std::string grip_failure(int fingers_gripping) {
  if (fingers_gripping >= 2) return {};
  return std::to_string(fingers_gripping) +
         " finger(s) touch the object after closing; a grasp needs two";
}

}  // namespace pickplan::sim::detail
