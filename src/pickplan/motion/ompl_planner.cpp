// OMPL's geometric planners on pickplan's joint space and checkers (OMPL headers stay in
// this file). The state space is a RealVectorStateSpace over the active joints; states are
// valid when the context's checker (re-checked exactly near the ends, as RRT-Connect does)
// says free; edges are checked by OMPL's discrete motion validator at `resolution`.
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <functional>
#include <map>
#include <mutex>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/motion/detail/joint_space.hpp"
#include "pickplan/motion/detail/planners.hpp"
#include "pickplan/motion/detail/recheck_checker.hpp"
#include "pickplan/motion/simplify.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace pickplan::motion::detail {
namespace {

using Factory = std::function<ob::PlannerPtr(const ob::SpaceInformationPtr&)>;

const std::map<std::string, Factory>& factories() {
  static const std::map<std::string, Factory> f = {
      {"RRTConnect", [](const auto& si) { return std::make_shared<og::RRTConnect>(si); }},
      {"RRT", [](const auto& si) { return std::make_shared<og::RRT>(si); }},
      {"RRTstar", [](const auto& si) { return std::make_shared<og::RRTstar>(si); }},
      {"InformedRRTstar", [](const auto& si) { return std::make_shared<og::InformedRRTstar>(si); }},
      {"BITstar", [](const auto& si) { return std::make_shared<og::BITstar>(si); }},
      {"PRM", [](const auto& si) { return std::make_shared<og::PRM>(si); }},
      {"PRMstar", [](const auto& si) { return std::make_shared<og::PRMstar>(si); }},
      {"KPIECE1", [](const auto& si) { return std::make_shared<og::KPIECE1>(si); }},
      {"BKPIECE1", [](const auto& si) { return std::make_shared<og::BKPIECE1>(si); }},
      {"EST", [](const auto& si) { return std::make_shared<og::EST>(si); }},
  };
  return f;
}

/// OMPL's random numbers come from one process-wide seed, settable only before the first
/// generator exists: the first OMPL call fixes it, later seeds are recorded but not applied.
void seed_ompl_once(std::uint64_t seed) {
  static std::once_flag once;
  std::call_once(once, [seed] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed & 0xffffffffu) | 1u);
  });
}

/// The space, validity checker and resolution of one context.
struct OmplSpace {
  const JointSpace& space;
  RecheckChecker checker;
  std::vector<double> q;  // full configuration scratch
  std::shared_ptr<ob::RealVectorStateSpace> ss;
  ob::SpaceInformationPtr si;

  OmplSpace(const PlanningContext& ctx, const JointSpace& sp, const std::vector<double>& base,
            double resolution, double recheck_radius)
      : space(sp), checker(*ctx.checker, ctx.exact, sp, recheck_radius), q(base) {
    const auto m = static_cast<unsigned>(sp.active.size());
    ss = std::make_shared<ob::RealVectorStateSpace>(m);
    ob::RealVectorBounds b(m);
    for (unsigned k = 0; k < m; ++k) b.setLow(k, sp.lo[k]), b.setHigh(k, sp.hi[k]);
    ss->setBounds(b);
    si = std::make_shared<ob::SpaceInformation>(ss);
    si->setStateValidityChecker([this](const ob::State* s) { return !collides(s); });
    si->setStateValidityCheckingResolution(resolution / ss->getMaximumExtent());
    si->setup();
  }
  bool collides(const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t k = 0; k < space.active.size(); ++k) q[space.active[k]] = v[k];
    return checker.in_collision(q);
  }
  ob::ScopedState<ob::RealVectorStateSpace> state(const std::vector<double>& full) const {
    ob::ScopedState<ob::RealVectorStateSpace> s(ss);
    for (std::size_t k = 0; k < space.active.size(); ++k) s[k] = full[space.active[k]];
    return s;
  }
  std::vector<std::vector<double>> to_path(const og::PathGeometric& p) const {
    std::vector<std::vector<double>> out;
    for (std::size_t i = 0; i < p.getStateCount(); ++i) {
      std::vector<double> f = q;
      const auto* v = p.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
      for (std::size_t k = 0; k < space.active.size(); ++k) f[space.active[k]] = v[k];
      out.push_back(std::move(f));
    }
    return out;
  }
  og::PathGeometric from_path(const std::vector<std::vector<double>>& path) const {
    og::PathGeometric p(si);
    for (const auto& f : path) p.append(state(f).get());
    return p;
  }
};

class OmplPlanner final : public MotionPlanner {
 public:
  explicit OmplPlanner(std::string name, Factory f) : name_(std::move(name)), factory_(f) {}
  std::string_view name() const override { return name_; }

  SimplifyResult simplify(const PlanningContext& ctx, std::span<const int> active,
                          const std::vector<std::vector<double>>& path,
                          const SimplifySettings& s) override {
    const Stopwatch watch;
    SimplifyResult r;
    const JointSpace sp(*ctx.model, active);
    if (sp.any_wraps || path.size() < 2) return simplify_path(ctx, active, path, s);
    OmplSpace os(ctx, sp, path.front(), s.resolution, s.exact_recheck_radius);
    os.checker.add_anchor(path.front());
    os.checker.add_anchor(path.back());
    og::PathGeometric p = os.from_path(path);
    r.length_before = path_length(*ctx.model, path, active);
    og::PathSimplifier ps(os.si);
    ps.simplify(p, ob::timedPlannerTerminationCondition(s.budget_s));
    r.path = os.to_path(p);
    r.path.front() = path.front();
    r.path.back() = path.back();
    r.length_after = path_length(*ctx.model, r.path, active);
    r.time_s = watch.seconds();
    return r;
  }

 protected:
  void do_plan(const PlanningContext& ctx, const MotionRequest& req, const PlannerSettings& s,
               MotionResult& r) override {
    const Deadline deadline(s.budget_s);
    seed_ompl_once(s.seed);
    if (s.certify_edges) {
      r.status = PlanStatus::kInvalidRequest;
      r.message = "OMPL's planners check edges at the resolution only; certify_edges needs "
                  "rrtc, ikrrt or grasp-rrt";
      return;
    }
    const JointSpace sp(*ctx.model, req.active_joints);
    if (sp.any_wraps) {
      r.status = PlanStatus::kInvalidRequest;
      r.message = "the OMPL adapter plans over bounded joints only; this robot's group has a "
                  "continuous joint (use --planner rrtc)";
      return;
    }
    OmplSpace os(ctx, sp, req.start, s.resolution, s.exact_recheck_radius);
    os.checker.add_anchor(req.start);
    for (const auto& g : req.goals) os.checker.add_anchor(g);
    auto pdef = std::make_shared<ob::ProblemDefinition>(os.si);
    pdef->addStartState(os.state(req.start));
    if (req.goals.size() == 1) {
      pdef->setGoalState(os.state(req.goals[0]));
    } else {
      auto goals = std::make_shared<ob::GoalStates>(os.si);
      for (const auto& g : req.goals) goals->addState(os.state(g));
      pdef->setGoal(goals);
    }
    ob::PlannerPtr planner = factory_(os.si);
    if (s.range > 0 && planner->params().hasParam("range"))
      planner->params().setParam("range", std::to_string(s.range));
    planner->setProblemDefinition(pdef);
    planner->setup();
    const auto status = planner->solve(ob::timedPlannerTerminationCondition(
        std::max(1e-6, deadline.remaining_s())));
    r.stats.states_checked = os.checker.primary_states();
    r.stats.exact_rechecks = os.checker.exact_states();
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      r.status = PlanStatus::kTimeout;
      r.message = "OMPL " + name_ + ": " + status.asString() + " within the budget";
      return;
    }
    const auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
    r.path = os.to_path(*path);
    r.path.front() = req.start;
    double best = 1e300;
    for (std::size_t g = 0; g < req.goals.size(); ++g) {
      const double d = sp.distance(r.path.back().data(), req.goals[g].data());
      if (d < best) best = d, r.goal_index = static_cast<int>(g);
    }
    r.path.back() = req.goals[r.goal_index];
    r.status = PlanStatus::kSolved;
  }

 private:
  std::string name_;
  Factory factory_;
};

}  // namespace

std::unique_ptr<MotionPlanner> make_ompl_planner(std::string_view name) {
  const auto it = factories().find(std::string(name));
  if (it == factories().end()) {
    std::string names;
    for (const auto& [n, f] : factories()) names += (names.empty() ? "" : ", ") + n;
    throw InputError("unknown OMPL planner '" + std::string(name) + "'; valid: " + names);
  }
  return std::make_unique<OmplPlanner>("ompl:" + it->first, it->second);
}

std::vector<std::string> ompl_planner_names() {
  std::vector<std::string> v;
  for (const auto& [n, f] : factories()) v.push_back(n);
  return v;
}

}  // namespace pickplan::motion::detail
