#pragma once
// The configuration space a planner searches: the active joints of a robot (their limits,
// which are continuous), full configurations built from a template, distances and steps.
#include <cmath>
#include <numbers>
#include <span>
#include <vector>

#include "pickplan/core/rng.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::motion::detail {

/// Wraps an angle difference to [-π, π].
inline double wrap_pi(double d) {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  if (d > std::numbers::pi || d < -std::numbers::pi) d -= kTwoPi * std::round(d / kTwoPi);
  return d;
}

struct JointSpace {
  int dof = 0;                  ///< full configuration size
  std::vector<int> active;      ///< q indices that move
  std::vector<double> lo, hi;   ///< per active joint ([-π, π] for continuous joints)
  std::vector<char> wraps;      ///< per active joint: continuous (no limits)
  bool any_wraps = false;

  JointSpace(const robot::RobotModel& model, std::span<const int> active_joints);

  /// Difference b - a of active joint k, the short way for continuous joints.
  double diff(int k, double a, double b) const { return wraps[k] ? wrap_pi(b - a) : b - a; }

  /// Euclidean distance over the active joints of two full configurations.
  double distance(const double* a, const double* b) const {
    double d = 0;
    for (std::size_t k = 0; k < active.size(); ++k) {
      const int j = active[k];
      const double e = diff(static_cast<int>(k), a[j], b[j]);
      d += e * e;
    }
    return std::sqrt(d);
  }
  /// out = a + t (b - a) (continuous joints the short way, not wrapped back); other joints
  /// copied from a.
  void interpolate(const double* a, const double* b, double t, double* out) const {
    for (int j = 0; j < dof; ++j) out[j] = a[j];
    for (std::size_t k = 0; k < active.size(); ++k) {
      const int j = active[k];
      out[j] = a[j] + t * diff(static_cast<int>(k), a[j], b[j]);
    }
  }
  /// Wraps continuous joints of a full configuration back into [-π, π].
  void normalize(double* q) const {
    if (!any_wraps) return;
    for (std::size_t k = 0; k < active.size(); ++k)
      if (wraps[k]) q[active[k]] = wrap_pi(q[active[k]]);
  }
  /// Active joints uniformly in their box; the others copied from `base`.
  void sample(Rng& rng, const double* base, double* out) const {
    for (int j = 0; j < dof; ++j) out[j] = base[j];
    for (std::size_t k = 0; k < active.size(); ++k) out[active[k]] = rng.uniform(lo[k], hi[k]);
  }
  /// Diagonal of the active joints' box.
  double extent() const {
    double d = 0;
    for (std::size_t k = 0; k < active.size(); ++k) d += (hi[k] - lo[k]) * (hi[k] - lo[k]);
    return std::sqrt(d);
  }
  /// b with continuous joints moved to lie within π of a: the straight line a → b' is the
  /// short motion.
  void unwrap_towards(const double* a, double* b) const {
    if (!any_wraps) return;
    for (std::size_t k = 0; k < active.size(); ++k)
      if (wraps[k]) b[active[k]] = a[active[k]] + wrap_pi(b[active[k]] - a[active[k]]);
  }
};

}  // namespace pickplan::motion::detail
