#include "pickplan/motion/time_parameterize.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/motion/detail/joint_space.hpp"
#include "pickplan/motion/detail/recheck_checker.hpp"

namespace pickplan::motion {
namespace {

using Vec = Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A piece of the blended path: a straight segment or a circular arc, by arc length.
struct Piece {
  bool arc = false;
  double length = 0;
  Vec p, u;           // line: start point, unit direction
  Vec c, x, y;        // arc: centre, unit vectors (start = c + r x, tangent y)
  double r = 0;
  bool stop_after = false;  // a corner without a blend follows: the speed is 0 there
  void eval(double s, Vec& q, Vec& dq, Vec& ddq) const {
    if (!arc) {
      q = p + s * u;
      dq = u;
      ddq.setZero();
      return;
    }
    const double th = s / r, ct = std::cos(th), st = std::sin(th);
    q = c + r * (x * ct + y * st);
    dq = -x * st + y * ct;
    ddq = -(x * ct + y * st) / r;
  }
};

struct Blend {
  double ell = 0;  // distance from the corner to where the arc starts, along each segment
  Vec c, x;
  double r = 0, alpha = 0;
};

/// Kunz–Stilman blend of corner q with incoming unit y1 and outgoing unit y2, bounded by
/// the deviation `delta` and by half of each adjacent segment (`half`).
bool make_blend(const Vec& q, const Vec& y1, const Vec& y2, double half, double delta, Blend& b) {
  const double cosa = std::clamp(y1.dot(y2), -1.0, 1.0);
  const double alpha = std::acos(cosa);
  if (alpha < 1e-6 || alpha > M_PI - 1e-6 || delta <= 0) return false;
  const double h = std::sin(alpha / 2) / (1 - std::cos(alpha / 2));
  b.ell = std::min(half, delta * h);
  b.r = b.ell / std::tan(alpha / 2);
  b.alpha = alpha;
  const Vec bis = (y2 - y1).normalized();
  b.c = q + bis * (b.r / std::cos(alpha / 2));
  b.x = (q - b.ell * y1 - b.c).normalized();
  return b.r > 1e-9;
}

class Parameterizer {
 public:
  Parameterizer(const PlanningContext& ctx, const detail::JointSpace& space,
                const std::vector<std::vector<double>>& path, const TimeParameterizeSettings& s)
      : ctx_(ctx), space_(space), s_(s), base_(path.front()) {
    for (const auto& q : path) {
      Vec v(space.active.size());
      for (std::size_t k = 0; k < space.active.size(); ++k) v[k] = q[space.active[k]];
      if (pts_.empty() || (v - pts_.back()).norm() > 1e-12) pts_.push_back(v);
    }
  }

  TimeParameterizeResult run(const Vec& vmax, const Vec& amax) {
    TimeParameterizeResult r;
    build_pieces(r);
    grid_and_profile(vmax, amax, r);
    return r;
  }

 private:
  std::vector<double> full(const Vec& v) const {
    std::vector<double> q = base_;
    for (std::size_t k = 0; k < space_.active.size(); ++k) q[space_.active[k]] = v[k];
    return q;
  }

  bool arc_free(const Blend& b, const Vec& y1) {
    if (!ctx_.checker) return true;
    const double len = b.r * b.alpha;
    const int n = std::max(2, static_cast<int>(std::ceil(len / s_.resolution)) + 1);
    std::vector<double> qs;
    qs.reserve(static_cast<std::size_t>(n) * space_.dof);
    for (int i = 0; i < n; ++i) {
      const double th = b.alpha * i / (n - 1);
      const Vec q = b.c + b.r * (b.x * std::cos(th) + y1 * std::sin(th));
      const auto f = full(q);
      qs.insert(qs.end(), f.begin(), f.end());
    }
    std::vector<std::uint8_t> out(n);
    checker_->in_collision_batch(qs, out);
    return std::none_of(out.begin(), out.end(), [](std::uint8_t o) { return o != 0; });
  }

  void build_pieces(TimeParameterizeResult& r) {
    std::optional<detail::RecheckChecker> rc;
    if (ctx_.checker && !pts_.empty()) {
      rc.emplace(*ctx_.checker, ctx_.exact, space_, s_.exact_recheck_radius);
      rc->add_anchor(full(pts_.front()));
      rc->add_anchor(full(pts_.back()));
      checker_ = &*rc;
    }
    Vec cursor = pts_.empty() ? Vec() : pts_.front();
    for (std::size_t i = 0; i + 1 < pts_.size(); ++i) {
      const Vec seg = pts_[i + 1] - pts_[i];
      const Vec y1 = seg.normalized();
      Blend b;
      bool blended = false, corner = i + 2 < pts_.size();
      if (corner) {
        const Vec y2 = (pts_[i + 2] - pts_[i + 1]).normalized();
        const double half = 0.5 * std::min(seg.norm(), (pts_[i + 2] - pts_[i + 1]).norm());
        for (double d = s_.max_deviation; d > s_.max_deviation / 64 && !blended; d *= 0.5)
          blended = make_blend(pts_[i + 1], y1, y2, half, d, b) && arc_free(b, y1);
        if (!blended && (y1 - y2).norm() < 1e-9) corner = false;  // straight on
      }
      const Vec end = blended ? Vec(pts_[i + 1] - b.ell * y1) : pts_[i + 1];
      Piece line;
      line.p = cursor;
      line.u = y1;
      line.length = (end - cursor).norm();
      line.stop_after = corner && !blended;
      if (line.length > 1e-12) pieces_.push_back(line);
      else if (line.stop_after && !pieces_.empty()) pieces_.back().stop_after = true;
      cursor = end;
      if (blended) {
        Piece a;
        a.arc = true;
        a.c = b.c;
        a.x = b.x;
        a.y = y1;
        a.r = b.r;
        a.length = b.r * b.alpha;
        pieces_.push_back(a);
        Vec dq(y1.size()), ddq(y1.size());
        a.eval(a.length, cursor, dq, ddq);
        ++r.blends;
      } else if (line.stop_after) {
        ++r.stops;
      }
    }
    checker_ = nullptr;
  }

  /// Largest ṡ² at a grid point (velocity limits, and an acceleration interval that exists).
  static double x_limit(const Vec& dq, const Vec& ddq, const Vec& vmax, const Vec& amax) {
    double x = kInf;
    const int m = static_cast<int>(dq.size());
    for (int j = 0; j < m; ++j) {
      const double A = std::abs(dq[j]);
      if (A > 1e-9) x = std::min(x, (vmax[j] / A) * (vmax[j] / A));
      else if (std::abs(ddq[j]) > 1e-12) x = std::min(x, amax[j] / std::abs(ddq[j]));
    }
    for (int j = 0; j < m; ++j) {
      if (std::abs(dq[j]) <= 1e-9) continue;
      const double bj = -ddq[j] / dq[j], aj = amax[j] / std::abs(dq[j]);
      for (int k = 0; k < m; ++k) {
        if (k == j || std::abs(dq[k]) <= 1e-9) continue;
        const double bk = -ddq[k] / dq[k], ak = amax[k] / std::abs(dq[k]);
        if (bj > bk) x = std::min(x, (aj + ak) / (bj - bk));
      }
    }
    return x;
  }
  /// The arc-length grid: per point s, q, q', q'' and the largest ṡ² it allows (0 at the
  /// ends and where the arm stops at a corner). Flat arrays, m values per point.
  struct Grid {
    int m = 0;
    std::vector<double> s, xmax, q, dq, ddq;
    std::size_t size() const { return s.size(); }
    const double* dq_at(std::size_t k) const { return dq.data() + k * m; }
    const double* ddq_at(std::size_t k) const { return ddq.data() + k * m; }
  };

  void add_point(Grid& g, const Piece& p, double at, double s, bool stop, const Vec& vmax,
                 const Vec& amax) {
    p.eval(at, q_, dq_, ddq_);
    g.s.push_back(s);
    g.q.insert(g.q.end(), q_.data(), q_.data() + g.m);
    g.dq.insert(g.dq.end(), dq_.data(), dq_.data() + g.m);
    g.ddq.insert(g.ddq.end(), ddq_.data(), ddq_.data() + g.m);
    g.xmax.push_back(stop ? 0.0 : std::max(0.0, x_limit(dq_, ddq_, vmax, amax)));
  }

  Grid make_grid(const Vec& vmax, const Vec& amax) {
    Grid g;
    g.m = static_cast<int>(space_.active.size());
    q_.resize(g.m), dq_.resize(g.m), ddq_.resize(g.m);
    double s0 = 0;
    bool zero_next = false;  // a corner without a blend: speed 0 at the next piece's start
    for (const Piece& p : pieces_) {
      const int n = std::max(1, static_cast<int>(std::ceil(p.length / s_.step)));
      for (int i = 0; i < n; ++i)
        add_point(g, p, p.length * i / n, s0 + p.length * i / n, i == 0 && zero_next, vmax, amax);
      s0 += p.length;
      zero_next = p.stop_after;
    }
    if (!pieces_.empty()) {
      add_point(g, pieces_.back(), pieces_.back().length, s0, true, vmax, amax);
      std::fill(g.ddq.end() - g.m, g.ddq.end(), 0.0);
      g.xmax.front() = 0;
    }
    return g;
  }

  /// ṡ² per grid point: the backward pass (largest x_k from which braking as hard as allowed
  /// reaches x_{k+1}), then the forward pass (accelerating as hard as allowed, never above
  /// it); u[k] is the path acceleration on [s_k, s_k+1].
  static void profile(const Grid& g, const Vec& amax, std::vector<double>& x,
                      std::vector<double>& u) {
    const std::size_t N = g.size();
    const int m = g.m;
    x = g.xmax;
    u.assign(N, 0.0);
    // Where the curvature term forces braking (the largest allowed s̈ is negative), the
    // speed must be low enough that braking that hard over one step keeps ṡ² >= 0.
    for (std::size_t k = 0; k + 1 < N; ++k) {
      const double d2 = 2 * (g.s[k + 1] - g.s[k]);
      const double *dq = g.dq_at(k), *ddq = g.ddq_at(k);
      for (int j = 0; j < m; ++j) {
        if (std::abs(dq[j]) <= 1e-9) continue;
        const double slope = 1 - d2 * ddq[j] / dq[j];
        if (slope < 0) x[k] = std::min(x[k], d2 * amax[j] / std::abs(dq[j]) / -slope);
      }
    }
    for (std::size_t k = N - 1; k-- > 0;) {
      const double d2 = 2 * (g.s[k + 1] - g.s[k]);
      const double *dq = g.dq_at(k), *ddq = g.ddq_at(k);
      double bound = x[k];
      for (int j = 0; j < m; ++j) {
        if (std::abs(dq[j]) <= 1e-9) continue;
        const double alpha = -amax[j] / std::abs(dq[j]), beta = -ddq[j] / dq[j];
        const double slope = 1 + d2 * beta;
        if (slope > 0) bound = std::min(bound, (x[k + 1] - d2 * alpha) / slope);
      }
      x[k] = std::max(0.0, bound);
    }
    for (std::size_t k = 0; k + 1 < N; ++k) {
      const double d2 = 2 * (g.s[k + 1] - g.s[k]);
      double hi = kInf;
      const double *dq = g.dq_at(k), *ddq = g.ddq_at(k);
      for (int j = 0; j < m; ++j)
        if (std::abs(dq[j]) > 1e-9)
          hi = std::min(hi, amax[j] / std::abs(dq[j]) - ddq[j] / dq[j] * x[k]);
      x[k + 1] = std::clamp(x[k] + d2 * hi, 0.0, x[k + 1]);
      u[k] = d2 > 0 ? (x[k + 1] - x[k]) / d2 : 0.0;
    }
    if (N >= 2) u[N - 1] = u[N - 2];
  }

  /// Trajectory points at grid points at least output_step apart (and wherever the arm
  /// stops), with times from the profile.
  void emit(const Grid& g, const std::vector<double>& x, const std::vector<double>& u,
            TimeParameterizeResult& r) const {
    robot::JointTrajectory& t = r.trajectory;
    for (int qi = 0; qi < space_.dof; ++qi)
      t.joint_names.push_back(ctx_.model->joints[ctx_.model->q_joints[qi]].name);
    const std::size_t N = g.size();
    const int m = g.m;
    double time = 0, last_s = -kInf;
    for (std::size_t k = 0; k < N; ++k) {
      if (k > 0) {
        const double ds = g.s[k] - g.s[k - 1], sum = std::sqrt(x[k - 1]) + std::sqrt(x[k]);
        time += sum > 1e-12 ? 2 * ds / sum : 2 * std::sqrt(ds / std::max(u[k - 1], 1e-12));
      }
      const bool keep = k + 1 == N || g.xmax[k] == 0 || g.s[k] - last_s >= s_.output_step - 1e-12;
      if (!keep) continue;
      last_s = g.s[k];
      robot::TrajectoryPoint p;
      p.positions = base_;
      p.velocities.assign(space_.dof, 0.0);
      p.accelerations.assign(space_.dof, 0.0);
      const double sd = std::sqrt(x[k]);
      const double *q = g.q.data() + k * m, *dq = g.dq_at(k), *ddq = g.ddq_at(k);
      for (int j = 0; j < m; ++j) {
        const int qi = space_.active[j];
        p.positions[qi] = q[j];
        p.velocities[qi] = dq[j] * sd;
        p.accelerations[qi] = dq[j] * u[k] + ddq[j] * x[k];
      }
      p.time_from_start = time;
      t.points.push_back(std::move(p));
    }
    if (t.points.empty()) {
      robot::TrajectoryPoint p;
      p.positions = base_;
      p.velocities.assign(space_.dof, 0.0);
      p.accelerations.assign(space_.dof, 0.0);
      t.points.push_back(std::move(p));
    }
  }

  void grid_and_profile(const Vec& vmax, const Vec& amax, TimeParameterizeResult& r) {
    const Grid g = make_grid(vmax, amax);
    std::vector<double> x, u;
    if (g.size() > 0) profile(g, amax, x, u);
    emit(g, x, u, r);
  }

  const PlanningContext& ctx_;
  const detail::JointSpace& space_;
  const TimeParameterizeSettings& s_;
  std::vector<double> base_;
  std::vector<Vec> pts_;
  std::vector<Piece> pieces_;
  collision::CollisionChecker* checker_ = nullptr;
  Vec q_, dq_, ddq_;  // make_grid scratch
};

Vec limits(const std::vector<double>& given, const std::vector<double>& fallback, double scale,
           const char* what) {
  Vec v(fallback.size());
  if (!given.empty() && given.size() != fallback.size())
    throw InputError(std::string("time_parameterize: ") + what + " has " +
                     std::to_string(given.size()) + " values for " +
                     std::to_string(fallback.size()) + " moving joints");
  for (std::size_t k = 0; k < fallback.size(); ++k) {
    v[k] = (given.empty() ? fallback[k] : given[k]) * scale;
    if (!(v[k] > 0) || !std::isfinite(v[k]))
      throw InputError(std::string("time_parameterize: ") + what + " of joint " +
                       std::to_string(k) + " must be a positive number");
  }
  return v;
}

}  // namespace

TimeParameterizeResult time_parameterize(const PlanningContext& ctx,
                                         std::span<const int> active_joints,
                                         const std::vector<std::vector<double>>& path,
                                         const TimeParameterizeSettings& s) {
  const Stopwatch watch;
  if (!ctx.model) throw InputError("time_parameterize: no robot");
  if (path.empty()) throw InputError("time_parameterize: empty path");
  for (const auto& q : path)
    if (q.size() != static_cast<std::size_t>(ctx.model->dof()))
      throw InputError("time_parameterize: a state has " + std::to_string(q.size()) +
                       " joint values, the robot has " + std::to_string(ctx.model->dof()));
  const auto in_unit = [](double v) { return v > 0 && v <= 1; };
  if (!in_unit(s.velocity_scaling) || !in_unit(s.acceleration_scaling))
    throw InputError("time_parameterize: velocity and acceleration scaling must lie in (0, 1]");
  if (!(s.step > 0) || !(s.max_deviation >= 0) || !(s.resolution > 0) || !(s.output_step >= 0))
    throw InputError("time_parameterize: step and resolution must be > 0, deviation >= 0");
  const detail::JointSpace space(*ctx.model, active_joints);
  std::vector<double> urdf_v, accel(space.active.size(), s.default_acceleration);
  for (int qi : space.active) {
    const double v = ctx.model->joints[ctx.model->q_joints[qi]].velocity;
    urdf_v.push_back(v > 0 ? v : s.default_velocity);
  }
  const Vec vmax = limits(s.max_velocity, urdf_v, s.velocity_scaling, "max_velocity");
  const Vec amax = limits(s.max_acceleration, accel, s.acceleration_scaling, "max_acceleration");
  Parameterizer p(ctx, space, path, s);
  auto r = p.run(vmax, amax);
  r.time_s = watch.seconds();
  return r;
}

}  // namespace pickplan::motion
