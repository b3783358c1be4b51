#include "pickplan/motion/detail/ik_goals.hpp"

#include <algorithm>

namespace pickplan::motion::detail {

IkGoals::IkGoals(const robot::RobotModel& model, const MotionRequest& req)
    : model_(model), req_(req), data_(model) {
  auto ik = robot::AnalyticIk::make(model, req.pose_goals.link, req.pose_goals.tip_offset);
  if (ik && !req.active_joints.empty()) {
    // Every chain joint must be free to move (the free joint of a 7-joint arm included).
    for (int j : ik->joints())
      if (std::find(req.active_joints.begin(), req.active_joints.end(), j) ==
          req.active_joints.end())
        ik.reset();  // it would move a joint the request holds still
  }
  analytic_ = std::move(ik);
  if (analytic_) branches_.resize(static_cast<std::size_t>(robot::AnalyticIk::kMaxSolutions) * model.dof());
}

int IkGoals::solve(int pose, std::span<const double> seed, int max_numeric, double budget_s,
                   std::uint64_t rng_seed, std::vector<double>& out) {
  const robot::Pose& target = req_.pose_goals.poses[static_cast<std::size_t>(pose)];
  if (analytic_) {
    const int fj = analytic_->free_joint();
    const int values = fj < 0 ? 1 : std::max(1, max_numeric);
    seed_.assign(seed.begin(), seed.end());
    int total = 0;
    for (int k = 0; k < values; ++k) {
      // The free joint: the seed's value first, then spread evenly over its range.
      if (k > 0) {
        const double lo = analytic_->free_lower(), hi = analytic_->free_upper();
        seed_[fj] = lo + (hi - lo) * (k - 0.5) / (values - 1);
      }
      const int n = analytic_->solve(target, seed_, branches_);
      out.insert(out.end(), branches_.begin(),
                 branches_.begin() + static_cast<std::ptrdiff_t>(n) * model_.dof());
      total += n;
    }
    return total;
  }
  robot::IkSettings s;
  s.joints = req_.active_joints;
  s.max_solutions = std::max(1, max_numeric);
  s.max_attempts = std::max(4, 2 * s.max_solutions);
  s.timeout_s = std::max(1e-5, budget_s);
  s.seed = rng_seed;
  const auto r = robot::solve_ik(model_, data_, req_.pose_goals.link, target, seed, s,
                                 req_.pose_goals.tip_offset);
  for (const auto& sol : r.solutions) out.insert(out.end(), sol.q.begin(), sol.q.end());
  return static_cast<int>(r.solutions.size());
}

}  // namespace pickplan::motion::detail
