#include "pickplan/robot/ik.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/rng.hpp"

namespace pickplan::robot {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

struct ErrorTerms {
  Vec6 e;                 // the weighted error vector the solver minimises
  double pe = 0, re = 0;  // plain position (m) / orientation (rad) errors
  double pw = 0, rw = 0;  // weighted position / orientation errors (the tolerances' measure)
};

// Pose error from current to target: [Δp; w·Δθ] in the base frame, or, with component
// weights, [Wp·Rtᵀ Δp; w·Wr·Rtᵀ Δθ] (target frame).
struct ErrorModel {
  const Pose& target;
  double w;
  bool weighted;
  Eigen::Matrix3d Rt;  // target rotation, transposed
  Vec3 wp, wr;

  ErrorTerms operator()(const Pose& cur) const {
    ErrorTerms t;
    Vec3 dp = target.translation() - cur.translation();
    const Eigen::AngleAxisd aa(target.linear() * cur.linear().transpose());
    Vec3 r = aa.axis() * aa.angle();
    t.pe = dp.norm();
    t.re = std::abs(aa.angle());
    if (weighted) {
      dp = wp.cwiseProduct(Rt * dp);
      r = wr.cwiseProduct(Rt * r);
      t.pw = dp.norm();
      t.rw = r.norm();
    } else {
      t.pw = t.pe;
      t.rw = t.re;
    }
    t.e.head<3>() = dp;
    t.e.tail<3>() = w * r;
    return t;
  }

  // Jacobian of the error vector's negative (rows as e), in place.
  void weigh(Eigen::Matrix<double, 6, Eigen::Dynamic>& J) const {
    if (weighted) {
      J.topRows<3>() = wp.asDiagonal() * (Rt * J.topRows<3>());
      J.bottomRows<3>() = (w * wr).asDiagonal() * (Rt * J.bottomRows<3>());
    } else {
      J.bottomRows<3>() *= w;
    }
  }
};

}  // namespace

// Hot kernel (bench_ik): every pose goal of the motion planners and the pick's reachability;
// the damped least-squares loop works in RobotData and fixed-size locals.
IkResult solve_ik(const RobotModel& model, RobotData& data, int tip_link, const Pose& target,
                  std::span<const double> q_seed, const IkSettings& s, const Pose& tip_offset) {
  Stopwatch clock;
  const Deadline deadline(s.timeout_s);
  const int n = model.dof();
  if (tip_link < 0 || tip_link >= static_cast<int>(model.links.size())) {
    throw InputError("solve_ik: tip link index out of range");
  }
  if (static_cast<int>(q_seed.size()) != n) {
    throw InputError("solve_ik: seed has " + std::to_string(q_seed.size()) + " values, the robot " +
                     std::to_string(n) + " joints");
  }
  if (!target.matrix().allFinite()) throw InputError("solve_ik: target pose is not finite");
  bool weighted = false;
  for (double x : s.weights) {
    if (!(x >= 0) || !std::isfinite(x)) {
      throw InputError("solve_ik: IkSettings::weights must be finite and ≥ 0");
    }
    weighted |= x != 1.0;
  }
  std::vector<char> active(n, s.joints.empty() ? 1 : 0);
  for (int j : s.joints) {
    if (j < 0 || j >= n) {
      throw InputError("solve_ik: IkSettings::joints holds q index " + std::to_string(j) +
                       "; the robot has " + std::to_string(n) + " joints");
    }
    active[j] = 1;
  }
  const bool free_mode = s.free_joint >= 0;
  if (free_mode) {
    if (s.free_joint >= n || !active[s.free_joint]) {
      throw InputError("solve_ik: IkSettings::free_joint " + std::to_string(s.free_joint) +
                       " is not one of the movable joints");
    }
    if (!(s.free_joint_step > 0)) throw InputError("solve_ik: free_joint_step must be > 0");
    if (s.free_joint_attempts < 1) throw InputError("solve_ik: free_joint_attempts must be ≥ 1");
    active[s.free_joint] = 0;
  }
  const int n_active = static_cast<int>(std::count(active.begin(), active.end(), 1));
  const bool masked = n_active < n;

  IkResult res;
  res.seed = s.seed;
  res.best.position_error = res.best.orientation_error = std::numeric_limits<double>::infinity();
  double best_cost = std::numeric_limits<double>::infinity();
  Rng rng(s.seed);
  std::vector<double> q(q_seed.begin(), q_seed.end()), trial(n);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, n);
  Eigen::VectorXd dq(n);
  // Fewer than 6 movable joints: solve the n × n normal equations (JᵀJ + λ²I) dq = Jᵀe.
  const bool under = n_active < 6;
  Eigen::MatrixXd H(n, n);
  Eigen::LDLT<Eigen::MatrixXd> ldlt_n(n);
  const ErrorModel err{target,
                       s.orientation_weight,
                       weighted,
                       target.linear().transpose(),
                       {s.weights[0], s.weights[1], s.weights[2]},
                       {s.weights[3], s.weights[4], s.weights[5]}};
  auto clamp = [&](std::vector<double>& x) {
    for (int i = 0; i < n; ++i) {
      const Joint& jt = model.joints[model.q_joints[i]];
      if (active[i] && jt.has_position_limits) x[i] = std::clamp(x[i], jt.lower, jt.upper);
    }
  };
  auto within = [&](const ErrorTerms& t) {
    return t.pw <= s.position_tolerance && t.rw <= s.orientation_tolerance;
  };
  bool timed_out = false;

  // One damped least-squares descent from q (in place); records best and solutions.
  auto descend = [&] {
    double lambda = 1e-2;
    forward_kinematics(model, data, q);
    ErrorTerms t = err(data.link_poses[tip_link] * tip_offset);
    double cost = t.e.squaredNorm();
    int stalls = 0;
    for (int it = 0; it < s.max_iterations && !within(t); ++it) {
      ++res.iterations;
      jacobian(model, data, tip_link, tip_offset.translation(), J);
      if (masked) {
        for (int i = 0; i < n; ++i) {
          if (!active[i]) J.col(i).setZero();
        }
      }
      err.weigh(J);
      if (under) {
        H.noalias() = J.transpose() * J;
        H.diagonal().array() += lambda * lambda;
        ldlt_n.compute(H);
        dq.noalias() = J.transpose() * t.e;
        dq = ldlt_n.solve(dq);
      } else {
        // dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e
        const Eigen::Matrix<double, 6, 6> A =
            J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
        dq.noalias() = J.transpose() * A.ldlt().solve(t.e);
      }
      for (int i = 0; i < n; ++i) trial[i] = active[i] ? q[i] + dq[i] : q[i];
      clamp(trial);
      forward_kinematics(model, data, trial);
      const ErrorTerms tt = err(data.link_poses[tip_link] * tip_offset);
      const double tc = tt.e.squaredNorm();
      if (tc < cost) {
        // A least-squares minimum above the tolerance (an unreachable pose) stops improving.
        stalls = cost - tc <= 1e-12 * cost ? stalls + 1 : 0;
        q.swap(trial);
        t = tt;
        cost = tc;
        lambda = std::max(lambda * 0.3, 1e-6);
        if (stalls >= 3) break;
      } else {
        lambda = std::min(lambda * 4.0, 1e3);
        forward_kinematics(model, data, q);
        if (lambda >= 1e3) break;  // stuck: restart
      }
      if ((it & 7) == 7 && deadline.expired()) {
        timed_out = true;
        break;
      }
    }
    if (cost < best_cost) {
      best_cost = cost;
      res.best.q = q;
      res.best.position_error = t.pe;
      res.best.orientation_error = t.re;
      res.best.residual = std::sqrt(cost);
    }
    if (!within(t)) return;
    double dseed = 0;
    for (int i = 0; i < n; ++i) dseed += (q[i] - q_seed[i]) * (q[i] - q_seed[i]);
    bool distinct = true;
    for (const auto& other : res.solutions) {
      double d2 = 0;
      for (int i = 0; i < n; ++i) d2 += (other.q[i] - q[i]) * (other.q[i] - q[i]);
      if (std::sqrt(d2) < s.distinct_distance) distinct = false;
    }
    if (distinct) res.solutions.push_back({q, t.pe, t.re, std::sqrt(dseed), std::sqrt(cost)});
  };
  auto enough = [&] {
    return static_cast<int>(res.solutions.size()) >= std::max(1, s.max_solutions);
  };
  // Start of an attempt: the seed (k == 0) or a random configuration, on the movable joints.
  auto start = [&](int k) {
    if (k > 0) {
      const auto r = random_configuration(model, rng);
      for (int i = 0; i < n; ++i) q[i] = active[i] ? r[i] : q_seed[i];
    } else {
      q.assign(q_seed.begin(), q_seed.end());
    }
    clamp(q);
  };

  if (!free_mode) {
    for (int attempt = 0; attempt < s.max_attempts && !enough(); ++attempt) {
      if (deadline.expired()) {
        timed_out = true;
        break;
      }
      ++res.attempts;
      start(attempt);
      descend();
    }
  } else {
    const int f = s.free_joint;
    const Joint& fj = model.joints[model.q_joints[f]];
    const double lo = fj.has_position_limits ? fj.lower : -std::numbers::pi;
    const double hi = fj.has_position_limits ? fj.upper : std::numbers::pi;
    const double v0 = std::clamp(q_seed[f], lo, hi);
    const double side = rng.uniform() < 0.5 ? 1.0 : -1.0;
    // v0, v0 ± step, v0 ± 2 step, ... within [lo, hi], the first side drawn from the seed.
    for (int k = 0; !enough() && !timed_out; ++k) {
      const double a = v0 + side * k * s.free_joint_step, b = v0 - side * k * s.free_joint_step;
      const bool a_in = a <= hi + 1e-12 && a >= lo - 1e-12,
                 b_in = k > 0 && b >= lo - 1e-12 && b <= hi + 1e-12;
      if (!a_in && !b_in) break;
      for (int side_k = 0; side_k < 2; ++side_k) {
        if (!(side_k == 0 ? a_in : b_in)) continue;
        const double v = side_k == 0 ? a : b;
        ++res.free_values;
        for (int t = 0; t < s.free_joint_attempts && !enough(); ++t) {
          if (deadline.expired()) {
            timed_out = true;
            break;
          }
          ++res.attempts;
          start(t);
          q[f] = std::clamp(v, lo, hi);
          descend();
        }
        if (enough() || timed_out) break;
      }
    }
  }
  std::sort(res.solutions.begin(), res.solutions.end(),
            [](const IkSolution& a, const IkSolution& b) {
              return a.distance_to_seed < b.distance_to_seed;
            });
  if (!res.solutions.empty()) {
    res.status = Status::kOk;
  } else if (timed_out) {
    res.status = Status::kTimeout;
  } else {
    res.status = Status::kNoResult;
    res.unreachable = true;
  }
  double dseed = 0;
  for (int i = 0; i < n && !res.best.q.empty(); ++i) {
    dseed += (res.best.q[i] - q_seed[i]) * (res.best.q[i] - q_seed[i]);
  }
  res.best.distance_to_seed = std::sqrt(dseed);
  res.time_s = clock.seconds();
  return res;
}

}  // namespace pickplan::robot
