// RRT-Connect (Kuffner & LaValle 2000): a tree from the start and one from the goals grow
// toward random samples in turn, the other tree greedily connecting to each new state.
// Trees are flat arrays reused across calls (no allocation once they have grown to a
// problem's size); edges are checked coarse to fine, eight states per checker batch.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/motion/detail/joint_space.hpp"
#include "pickplan/motion/detail/planners.hpp"
#include "pickplan/motion/detail/recheck_checker.hpp"

namespace pickplan::motion::detail {
namespace {

using StepNorm = collision::CollisionChecker::StepNorm;

struct Tree {
  int dof = 0;
  std::vector<double> q;    // node i at q[i * dof]
  std::vector<int> parent;  // -1 for a root
  std::vector<int> root;    // index of the root (goal) a node descends from
  void clear(int n) {
    dof = n;
    q.clear();
    parent.clear();
    root.clear();
  }
  int size() const { return static_cast<int>(parent.size()); }
  const double* at(int i) const { return q.data() + static_cast<std::size_t>(i) * dof; }
  int add(const double* x, int par) {
    q.insert(q.end(), x, x + dof);
    parent.push_back(par);
    root.push_back(par < 0 ? size() - 1 : root[par]);
    return size() - 1;
  }
  int nearest(const JointSpace& sp, const double* x) const {
    int best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (int i = 0; i < size(); ++i) {
      const double d = sp.distance(at(i), x);
      if (d < bd) bd = d, best = i;
    }
    return best;
  }
};

enum class Extend { kTrapped, kAdvanced, kReached };

class RrtConnect final : public MotionPlanner {
 public:
  std::string_view name() const override { return "rrtc"; }

 protected:
  void do_plan(const PlanningContext& ctx, const MotionRequest& req, const PlannerSettings& s,
               MotionResult& r) override {
    const Deadline deadline(s.budget_s);
    const JointSpace space(*ctx.model, req.active_joints);
    RecheckChecker checker(*ctx.checker, ctx.exact, space, s.exact_recheck_radius);
    checker.add_anchor(req.start);
    for (const auto& g : req.goals) checker.add_anchor(g);
    const int n = space.dof;
    const double range = s.range > 0 ? s.range : 0.2 * space.extent();
    Run run{space, checker, s.resolution, range, r.stats};
    trees_[0].clear(n);
    trees_[1].clear(n);
    trees_[0].add(req.start.data(), -1);
    for (const auto& g : req.goals) trees_[1].add(g.data(), -1);
    sample_.resize(n);
    step_.resize(n);

    // A straight line to a goal first: free problems need no tree.
    for (int g = 0; g < trees_[1].size(); ++g)
      if (run.edge_free(trees_[0].at(0), trees_[1].at(g))) {
        finish(space, 0, g, r);
        checker_stats(checker, r);
        return;
      }
    Rng rng(s.seed);
    int cur = 0;
    while (!deadline.expired()) {
      if (static_cast<std::size_t>(trees_[0].size() + trees_[1].size()) >= s.max_nodes) {
        r.status = PlanStatus::kTimeout;
        r.message = "no path within " + std::to_string(s.max_nodes) + " tree nodes";
        checker_stats(checker, r);
        return;
      }
      ++r.stats.iterations;
      space.sample(rng, req.start.data(), sample_.data());
      Tree& a = trees_[cur];
      Tree& b = trees_[1 - cur];
      const int na = a.nearest(space, sample_.data());
      if (extend(run, a, na, sample_.data()) != Extend::kTrapped) {
        const int added = a.size() - 1;
        const double* target = a.at(added);
        int from = b.nearest(space, target);
        Extend e;
        while ((e = extend(run, b, from, target)) == Extend::kAdvanced) from = b.size() - 1;
        if (e == Extend::kReached) {
          const int nb = b.size() - 1;
          finish(space, cur == 0 ? added : nb, cur == 0 ? nb : added, r);
          checker_stats(checker, r);
          return;
        }
      }
      cur = 1 - cur;
    }
    r.status = PlanStatus::kTimeout;
    r.message = "no path within the budget of " + std::to_string(s.budget_s) + " s";
    checker_stats(checker, r);
  }

 private:
  struct Run {
    const JointSpace& space;
    RecheckChecker& checker;
    double resolution, range;
    PlanStats& stats;
    bool edge_free(const double* a, const double* b) {
      int states = 0;
      const int n = space.dof;
      ++stats.edges_checked;
      const bool hit = checker.motion_in_collision(std::span<const double>(a, n),
                                                   std::span<const double>(b, n), resolution,
                                                   &states, StepNorm::kEuclidean);
      return !hit;
    }
  };

  /// One step of tree t from node `from` toward `target` (at most `range`).
  Extend extend(Run& run, Tree& t, int from, const double* target) {
    const double* q = t.at(from);
    const double d = run.space.distance(q, target);
    const bool reach = d <= run.range;
    run.space.interpolate(q, target, reach ? 1.0 : run.range / d, step_.data());
    if (!run.edge_free(q, step_.data())) return Extend::kTrapped;
    run.space.normalize(step_.data());
    t.add(step_.data(), from);
    return reach ? Extend::kReached : Extend::kAdvanced;
  }

  /// Path from the start-tree node `ia` to the goal-tree node `ib`.
  void finish(const JointSpace& space, int ia, int ib, MotionResult& r) {
    std::vector<std::vector<double>> path;
    const int n = space.dof;
    for (int i = ia; i >= 0; i = trees_[0].parent[i])
      path.emplace_back(trees_[0].at(i), trees_[0].at(i) + n);
    std::reverse(path.begin(), path.end());
    // ib's state equals the last start-tree state when the trees met there: skip it.
    int i = ib;
    if (!path.empty() && space.distance(path.back().data(), trees_[1].at(i)) == 0)
      i = trees_[1].parent[i];
    for (; i >= 0; i = trees_[1].parent[i]) path.emplace_back(trees_[1].at(i), trees_[1].at(i) + n);
    for (std::size_t k = 1; k < path.size(); ++k)
      space.unwrap_towards(path[k - 1].data(), path[k].data());
    r.path = std::move(path);
    r.goal_index = trees_[1].root[ib];
    r.status = PlanStatus::kSolved;
    r.message.clear();
    r.stats.nodes = static_cast<std::size_t>(trees_[0].size() + trees_[1].size());
  }

  static void checker_stats(const RecheckChecker& c, MotionResult& r) {
    r.stats.states_checked = c.primary_states();
    r.stats.exact_rechecks = c.exact_states();
  }

  Tree trees_[2];
  std::vector<double> sample_, step_;
};

}  // namespace

std::unique_ptr<MotionPlanner> make_rrt_connect() { return std::make_unique<RrtConnect>(); }

}  // namespace pickplan::motion::detail
