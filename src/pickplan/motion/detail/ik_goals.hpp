#pragma once
// Inverse kinematics of a request's pose goals, for the planners: closed form when the chain
// to the goal link allows it and its joints may all move, numeric (robot::solve_ik over the
// active joints) otherwise.
#include <optional>
#include <vector>

#include "pickplan/core/rng.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/robot/analytic_ik.hpp"
#include "pickplan/robot/ik.hpp"

namespace pickplan::motion::detail {

class IkGoals {
 public:
  IkGoals(const robot::RobotModel& model, const MotionRequest& req);
  bool analytic() const { return analytic_.has_value(); }
  /// Closed form with a free joint (7-joint arms): a pose's solutions depend on its value.
  bool free_joint() const { return analytic_ && analytic_->free_joint() >= 0; }

  /// Solutions within the joint limits for pose `pose` of the request, appended to `out`
  /// (full configurations, dof() values each): every closed-form branch (7-joint arms: at
  /// `max_numeric` values of the free joint, the seed's first, the others spread over its
  /// range), or up to `max_numeric` numeric ones from `seed` (a full configuration) within
  /// `budget_s`.
  /// Returns how many were appended.
  int solve(int pose, std::span<const double> seed, int max_numeric, double budget_s,
            std::uint64_t rng_seed, std::vector<double>& out);

 private:
  const robot::RobotModel& model_;
  const MotionRequest& req_;
  std::optional<robot::AnalyticIk> analytic_;
  robot::RobotData data_;
  std::vector<double> branches_, seed_;
};

}  // namespace pickplan::motion::detail
