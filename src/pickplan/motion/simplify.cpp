#include "pickplan/motion/simplify.hpp"

#include <algorithm>
#include <cmath>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/rng.hpp"
#include "pickplan/motion/detail/joint_space.hpp"
#include "pickplan/motion/detail/recheck_checker.hpp"

namespace pickplan::motion {
namespace {

using Path = std::vector<std::vector<double>>;
using StepNorm = collision::CollisionChecker::StepNorm;

struct Simplifier {
  const detail::JointSpace& space;
  detail::RecheckChecker& checker;
  const SimplifySettings& s;
  const Deadline& deadline;
  SimplifyResult& r;

  bool free(const std::vector<double>& a, const std::vector<double>& b) {
    ++r.edges_checked;
    if (checker.motion_in_collision(a, b, s.resolution, nullptr, StepNorm::kEuclidean))
      return false;
    if (!s.certify_edges) return true;
    const collision::CertifyResult c = checker.certify_motion(a, b);
    r.certify_states += static_cast<std::size_t>(c.states);
    r.edges_certified += c.certified;
    return c.certified;
  }
  bool out_of_time() {
    if (deadline.expired()) r.timed_out = true;
    return r.timed_out;
  }
  std::vector<double> lerp(const std::vector<double>& a, const std::vector<double>& b, double t) {
    std::vector<double> out(a.size());
    for (std::size_t j = 0; j < a.size(); ++j) out[j] = a[j] + t * (b[j] - a[j]);
    return out;
  }
  double dist(const std::vector<double>& a, const std::vector<double>& b) const {
    return space.distance(a.data(), b.data());
  }

  /// From each vertex, the farthest later vertex it sees directly.
  void reduce_vertices(Path& p) {
    for (std::size_t i = 0; i + 2 < p.size() && !out_of_time(); ++i)
      for (std::size_t j = p.size() - 1; j >= i + 2; --j)
        if (free(p[i], p[j])) {
          p.erase(p.begin() + static_cast<long>(i) + 1, p.begin() + static_cast<long>(j));
          break;
        }
  }

  /// Random partial shortcuts: two points on different segments joined directly when that
  /// is shorter and free.
  void shortcut(Path& p, Rng& rng) {
    int misses = 0;
    while (misses < s.shortcut_failures && p.size() >= 3 && !out_of_time()) {
      std::vector<double> cum(p.size(), 0.0);
      for (std::size_t i = 1; i < p.size(); ++i) cum[i] = cum[i - 1] + dist(p[i - 1], p[i]);
      const double total = cum.back();
      double t1 = rng.uniform(0, total), t2 = rng.uniform(0, total);
      if (t1 > t2) std::swap(t1, t2);
      const auto seg = [&](double t) {
        const auto it = std::upper_bound(cum.begin(), cum.end(), t);
        return std::min<std::size_t>(p.size() - 2, static_cast<std::size_t>(it - cum.begin()) - 1);
      };
      const std::size_t a = seg(t1), b = seg(t2);
      if (b <= a) {
        ++misses;
        continue;
      }
      const auto at = [&](std::size_t k, double t) {
        const double len = cum[k + 1] - cum[k];
        return lerp(p[k], p[k + 1], len > 0 ? std::clamp((t - cum[k]) / len, 0.0, 1.0) : 0.0);
      };
      auto q1 = at(a, t1), q2 = at(b, t2);
      const double old_len = (cum[a + 1] - t1) + (cum[b] - cum[a + 1]) + (t2 - cum[b]);
      if (dist(q1, q2) >= old_len - 1e-9 || !free(q1, q2)) {
        ++misses;
        continue;
      }
      misses = 0;
      Path next(p.begin(), p.begin() + static_cast<long>(a) + 1);
      if (dist(q1, p[a]) > 1e-9) next.push_back(std::move(q1));
      if (dist(q2, p[b + 1]) > 1e-9) next.push_back(std::move(q2));
      next.insert(next.end(), p.begin() + static_cast<long>(b) + 1, p.end());
      p = std::move(next);
    }
  }

  /// Corner rounding (OMPL's smoothBSpline idea): split every edge, then move each interior
  /// vertex halfway toward the middle of its neighbours where both new edges are free.
  void smooth(Path& p) {
    for (int round = 0; round < s.smooth_rounds && p.size() >= 3 && !out_of_time(); ++round) {
      Path split{p[0]};
      for (std::size_t i = 1; i < p.size(); ++i) {
        split.push_back(lerp(p[i - 1], p[i], 0.5));
        split.push_back(p[i]);
      }
      p = std::move(split);
      for (std::size_t i = 1; i + 1 < p.size() && !out_of_time(); ++i) {
        auto mid = lerp(lerp(p[i - 1], p[i], 0.5), lerp(p[i], p[i + 1], 0.5), 0.5);
        if (free(p[i - 1], mid) && free(mid, p[i + 1])) p[i] = std::move(mid);
      }
      collapse(p);
    }
  }

  /// Drops vertices that lie (nearly) on the straight line of their neighbours.
  void collapse(Path& p) {
    Path out{p[0]};
    for (std::size_t i = 1; i + 1 < p.size(); ++i) {
      const double via = dist(out.back(), p[i]) + dist(p[i], p[i + 1]);
      // With certify_edges a vertex goes only when the straight edge past it is certified too.
      if (via - dist(out.back(), p[i + 1]) > 1e-6 * std::max(1.0, via) ||
          (s.certify_edges && !free(out.back(), p[i + 1])))
        out.push_back(p[i]);
    }
    out.push_back(p.back());
    p = std::move(out);
  }
};

}  // namespace

SimplifyResult simplify_path(const PlanningContext& ctx, std::span<const int> active_joints,
                             const Path& path, const SimplifySettings& settings) {
  const Stopwatch watch;
  if (!ctx.model || !ctx.checker) throw InputError("simplify_path: no robot or checker");
  if (path.size() < 2) throw InputError("simplify_path: a path needs at least 2 states");
  for (const auto& q : path)
    if (q.size() != static_cast<std::size_t>(ctx.model->dof()))
      throw InputError("simplify_path: a state has " + std::to_string(q.size()) +
                       " joint values, the robot has " + std::to_string(ctx.model->dof()));
  const detail::JointSpace space(*ctx.model, active_joints);
  for (const auto* end : {&path.front(), &path.back()})
    if (ctx.checker->in_collision(*end) && (!ctx.exact || ctx.exact->in_collision(*end)))
      throw InputError("simplify_path: the path's " +
                       std::string(end == &path.front() ? "first" : "last") +
                       " state is in collision");
  detail::RecheckChecker checker(*ctx.checker, ctx.exact, space, settings.exact_recheck_radius);
  checker.add_anchor(path.front());
  checker.add_anchor(path.back());
  const Deadline deadline(settings.budget_s);
  SimplifyResult r;
  r.length_before = path_length(*ctx.model, path, active_joints);
  Path p = path;
  Simplifier s{space, checker, settings, deadline, r};
  Rng rng(settings.seed);
  s.reduce_vertices(p);
  s.shortcut(p, rng);
  s.smooth(p);
  s.shortcut(p, rng);
  r.length_after = path_length(*ctx.model, p, active_joints);
  if (r.length_after > r.length_before) {  // smoothing that did not pay: keep the input
    p = path;
    r.length_after = r.length_before;
  }
  r.path = std::move(p);
  r.states_checked = checker.primary_states();
  r.exact_rechecks = checker.exact_states();
  r.time_s = watch.seconds();
  return r;
}

}  // namespace pickplan::motion
