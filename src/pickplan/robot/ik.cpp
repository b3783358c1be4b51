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

// Pose error [Δp; w·Δθ] (base frame) from current to target.
Vec6 pose_error(const Pose& cur, const Pose& target, double w, double& pos_err, double& rot_err) {
  Vec6 e;
  e.head<3>() = target.translation() - cur.translation();
  const Eigen::AngleAxisd aa(target.linear() * cur.linear().transpose());
  const Vec3 r = aa.axis() * aa.angle();
  e.tail<3>() = w * r;
  pos_err = e.head<3>().norm();
  rot_err = std::abs(aa.angle());
  return e;
}

}  // namespace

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
  IkResult res;
  res.seed = s.seed;
  res.best.position_error = res.best.orientation_error = std::numeric_limits<double>::infinity();
  double best_cost = std::numeric_limits<double>::infinity();
  Rng rng(s.seed);
  std::vector<double> q(q_seed.begin(), q_seed.end()), trial(n);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, n);
  Eigen::VectorXd dq(n);
  const double w = s.orientation_weight;
  auto clamp = [&](std::vector<double>& x) {
    for (int i = 0; i < n; ++i) {
      const Joint& jt = model.joints[model.q_joints[i]];
      if (jt.has_position_limits) x[i] = std::clamp(x[i], jt.lower, jt.upper);
    }
  };
  for (int attempt = 0; attempt < s.max_attempts; ++attempt) {
    if (deadline.expired()) {
      res.status = res.solutions.empty() ? Status::kTimeout : Status::kOk;
      break;
    }
    ++res.attempts;
    if (attempt > 0) {
      q = random_configuration(model, rng);
    } else {
      clamp(q);
    }
    double lambda = 1e-2;
    double pe = 0, re = 0;
    forward_kinematics(model, data, q);
    Vec6 e = pose_error(data.link_poses[tip_link] * tip_offset, target, w, pe, re);
    double cost = e.squaredNorm();
    bool solved = false;
    for (int it = 0; it < s.max_iterations; ++it) {
      ++res.iterations;
      if (pe <= s.position_tolerance && re <= s.orientation_tolerance) {
        solved = true;
        break;
      }
      jacobian(model, data, tip_link, tip_offset.translation(), J);
      J.bottomRows<3>() *= w;
      // dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e
      const Eigen::Matrix<double, 6, 6> A =
          J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
      dq.noalias() = J.transpose() * A.ldlt().solve(e);
      for (int i = 0; i < n; ++i) trial[i] = q[i] + dq[i];
      clamp(trial);
      forward_kinematics(model, data, trial);
      double tpe = 0, tre = 0;
      const Vec6 te = pose_error(data.link_poses[tip_link] * tip_offset, target, w, tpe, tre);
      const double tc = te.squaredNorm();
      if (tc < cost) {
        q.swap(trial);
        e = te;
        cost = tc;
        pe = tpe;
        re = tre;
        lambda = std::max(lambda * 0.3, 1e-6);
      } else {
        lambda = std::min(lambda * 4.0, 1e3);
        forward_kinematics(model, data, q);
        if (lambda >= 1e3) break;  // stuck: restart
      }
      if ((it & 7) == 7 && deadline.expired()) break;
    }
    if (pe <= s.position_tolerance && re <= s.orientation_tolerance) solved = true;
    if (cost < best_cost) {
      best_cost = cost;
      res.best.q = q;
      res.best.position_error = pe;
      res.best.orientation_error = re;
    }
    if (solved) {
      double dseed = 0;
      for (int i = 0; i < n; ++i) dseed += (q[i] - q_seed[i]) * (q[i] - q_seed[i]);
      dseed = std::sqrt(dseed);
      bool distinct = true;
      for (const auto& other : res.solutions) {
        double d2 = 0;
        for (int i = 0; i < n; ++i) d2 += (other.q[i] - q[i]) * (other.q[i] - q[i]);
        if (std::sqrt(d2) < s.distinct_distance) distinct = false;
      }
      if (distinct) res.solutions.push_back({q, pe, re, dseed});
      if (static_cast<int>(res.solutions.size()) >= std::max(1, s.max_solutions)) break;
    }
  }
  std::sort(res.solutions.begin(), res.solutions.end(),
            [](const IkSolution& a, const IkSolution& b) {
              return a.distance_to_seed < b.distance_to_seed;
            });
  if (!res.solutions.empty()) res.status = Status::kOk;
  double dseed = 0;
  for (int i = 0; i < n && !res.best.q.empty(); ++i) {
    dseed += (res.best.q[i] - q_seed[i]) * (res.best.q[i] - q_seed[i]);
  }
  res.best.distance_to_seed = std::sqrt(dseed);
  res.time_s = clock.seconds();
  return res;
}

}  // namespace pickplan::robot
