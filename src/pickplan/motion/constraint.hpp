#pragma once
// Path constraints: a link's orientation kept within bounds along the whole motion (MoveIt's
// path_constraints.orientation_constraints; carry a cup upright). A constrained context wraps
// the planning context's checkers so that a state violating the constraint counts as
// colliding: every edge the planners, the simplifier and the time parameterization check is
// then checked for the constraint at the same states, and RRT-Connect projects its samples and
// steps onto the constraint so that its trees can grow.
#include <memory>
#include <span>
#include <string>

#include "pickplan/motion/planner.hpp"

namespace pickplan::motion {

/// The rotation vector of target⁻¹ · R(link at q) (target frame).
robot::Vec3 orientation_error(const robot::RobotModel& model, robot::RobotData& data,
                              const OrientationConstraint& c, std::span<const double> q);

/// A planning context whose checkers also reject states outside the constraint, by a margin
/// that covers what an edge checked at `resolution` (Euclidean, rad) can do between two of its
/// states: half a step turns the link by at most √n·resolution/2 (n moving joints).
class ConstrainedContext {
 public:
  ConstrainedContext(const PlanningContext& ctx, const OrientationConstraint& c,
                     std::span<const int> active_joints, double resolution);
  ~ConstrainedContext();
  const PlanningContext& context() const { return ctx_; }
  double margin() const;
  /// Whether q lies within the tolerance less the margin.
  bool satisfied(std::span<const double> q);
  /// Moves q (active joints only, within their limits) onto the constraint by damped
  /// Gauss–Newton steps on the constrained axes; true when it got there.
  bool project(std::span<double> q);
  /// Empty when q satisfies the constraint, else by how much it misses ("x 12.3° > 10°").
  std::string violation(std::span<const double> q);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PlanningContext ctx_;
};

}  // namespace pickplan::motion
