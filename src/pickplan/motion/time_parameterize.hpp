#pragma once
// Time-optimal parameterization of a joint-space path under joint velocity and acceleration
// limits. The path's corners are rounded with circular blends of bounded deviation
// (Kunz & Stilman 2012), each blend collision-checked (shrunk, or dropped for a stop at the
// corner, when it collides); the speed along the path comes from the phase plane
// (s, ṡ²): a grid over the arc length, the largest ṡ² each grid point allows, a backward pass
// (can still brake) and a forward pass (can accelerate), with the constraints enforced at
// every grid point (the trajectory's samples).
#include <span>
#include <vector>

#include "pickplan/motion/planner.hpp"
#include "pickplan/robot/trajectory.hpp"

namespace pickplan::motion {

struct TimeParameterizeSettings {
  /// Per active joint (rad/s or m/s); empty: the URDF's velocity limits, or
  /// default_velocity where the URDF gives none.
  std::vector<double> max_velocity;
  /// Per active joint (rad/s² or m/s²); empty: default_acceleration for every joint.
  std::vector<double> max_acceleration;
  double default_velocity = 1.0;
  double default_acceleration = 5.0;
  double velocity_scaling = 1.0;      ///< in (0, 1]: multiplies every velocity limit
  double acceleration_scaling = 1.0;  ///< in (0, 1]: multiplies every acceleration limit
  double max_deviation = 0.05;        ///< largest distance (rad) a blend keeps from its corner
  double step = 0.01;                 ///< arc-length grid step (rad)
  /// Trajectory points are grid points at least this far apart along the path (rad), plus
  /// the ends and every stop; each satisfies the limits.
  double output_step = 0.05;
  double resolution = 1.0 / 32;       ///< blend collision-check step (rad)
  double exact_recheck_radius = 0.3;  ///< as PlannerSettings::exact_recheck_radius
};

struct TimeParameterizeResult {
  robot::JointTrajectory trajectory;  ///< every moving joint of the robot, in q order
  double time_s = 0;                  ///< computing time
  int blends = 0;                     ///< corners rounded
  int stops = 0;                      ///< corners where the blend collided: the arm stops there
};

/// Throws InputError for a path with states of the wrong size, limits of the wrong count
/// or not > 0, scalings outside (0, 1], step or deviation not > 0. A path of one state (or
/// of identical states) gives a one-point trajectory. ctx.checker checks the blends.
TimeParameterizeResult time_parameterize(const PlanningContext& ctx,
                                         std::span<const int> active_joints,
                                         const std::vector<std::vector<double>>& path,
                                         const TimeParameterizeSettings& settings = {});

}  // namespace pickplan::motion
