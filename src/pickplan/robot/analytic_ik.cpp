#include "pickplan/robot/analytic_ik.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace pickplan::robot {
namespace {

using Mat3 = Eigen::Matrix3d;
constexpr double kTwoPi = 2 * std::numbers::pi;

Mat3 rotation(const Vec3& w, double q) { return Eigen::AngleAxisd(q, w).toRotationMatrix(); }

/// Rotation by q about the line through p along w.
Pose screw(const Vec3& w, const Vec3& p, double q) {
  Pose E = Pose::Identity();
  E.linear() = rotation(w, q);
  E.translation() = p - E.linear() * p;
  return E;
}

/// Subproblem "rotation to a projection": the angles q with a · R(w, q) x = c (w unit).
/// a cos q + b sin q + d = c with the parts of x along and across w. Returns how many (0–2).
int rotate_to_projection(const Vec3& w, const Vec3& x, const Vec3& a, double c, double tol,
                         double out[2]) {
  const Vec3 along = w.dot(x) * w;
  const Vec3 across = x - along;
  const double k1 = a.dot(across), k2 = a.dot(w.cross(across)), rhs = c - a.dot(along);
  const double r = std::hypot(k1, k2);
  if (r < 1e-12) return 0;  // the projection does not depend on q: degenerate here
  double ratio = rhs / r;
  if (std::abs(ratio) > 1) {
    if (std::abs(rhs) - r > tol) return 0;
    ratio = std::clamp(ratio, -1.0, 1.0);
  }
  const double phase = std::atan2(k2, k1), spread = std::acos(ratio);
  out[0] = phase + spread;
  out[1] = phase - spread;
  return spread < 1e-12 ? 1 : 2;
}

/// Subproblem "rotation of x onto y" about w (their parts across w); nullopt when x has none.
std::optional<double> rotate_onto(const Vec3& w, const Vec3& x, const Vec3& y) {
  const Vec3 xa = x - w.dot(x) * w, ya = y - w.dot(y) * w;
  if (xa.norm() < 1e-12 || ya.norm() < 1e-12) return std::nullopt;
  return std::atan2(w.dot(xa.cross(ya)), xa.dot(ya));
}

double wrap(double a) { return a - kTwoPi * std::round(a / kTwoPi); }

/// Subproblem "two intersecting rotations": the pairs (qa, qb) with R(wa, qa) R(wb, qb) z = p
/// for vectors z, p from the axes' meeting point. Returns how many (0–2).
int two_rotations(const Vec3& wa, const Vec3& wb, const Vec3& z, const Vec3& p, double tol,
                  double qa[2], double qb[2]) {
  const double k = wa.dot(wb);
  const Vec3 n = wa.cross(wb);
  const double s2 = n.squaredNorm();
  if (s2 < 1e-12) return 0;
  // c = R(wb, qb) z = α wa + β wb + γ (wa × wb): wa·c = wa·p, wb·c = wb·z, |c| = |z|.
  const double alpha = (wa.dot(p) - k * wb.dot(z)) / (1 - k * k);
  const double beta = (wb.dot(z) - k * wa.dot(p)) / (1 - k * k);
  double g2 = (z.squaredNorm() - alpha * alpha - beta * beta - 2 * alpha * beta * k) / s2;
  if (g2 < 0) {
    if (g2 < -tol) return 0;
    g2 = 0;
  }
  const double g = std::sqrt(g2);
  int m = 0;
  for (double sign : {1.0, -1.0}) {
    if (sign < 0 && g < 1e-12) break;
    const Vec3 c = alpha * wa + beta * wb + sign * g * n;
    const auto b = rotate_onto(wb, z, c);
    const auto a = rotate_onto(wa, c, p);
    if (!a || !b) continue;
    qa[m] = *a;
    qb[m] = *b;
    ++m;
  }
  return m;
}

/// Distance of point x from the line through p along unit w.
double line_distance(const Vec3& x, const Vec3& p, const Vec3& w) {
  const Vec3 d = x - p;
  return (d - w.dot(d) * w).norm();
}

}  // namespace

std::optional<AnalyticIk> AnalyticIk::make(const RobotModel& model, int tip_link,
                                           const Pose& tip_offset, std::string* why) {
  auto fail = [&](std::string reason) -> std::optional<AnalyticIk> {
    if (why) *why = std::move(reason);
    return std::nullopt;
  };
  if (tip_link < 0 || tip_link >= static_cast<int>(model.links.size())) {
    return fail("tip link index out of range");
  }
  std::vector<int> chain;  // moving joints, tip to root
  for (const int j : joints_to_root(model, tip_link)) {
    const Joint& J = model.joints[j];
    if (J.type != JointType::kFixed) {
      if (J.type == JointType::kPrismatic) return fail("joint '" + J.name + "' is prismatic");
      if (J.mimic || J.q_index < 0) return fail("joint '" + J.name + "' follows another joint");
      chain.push_back(j);
    }
  }
  if (chain.size() < 5 || chain.size() > 7) {
    return fail("the chain to '" + model.links[tip_link].name + "' has " +
                std::to_string(chain.size()) + " moving joints, not 5, 6 or 7");
  }
  std::reverse(chain.begin(), chain.end());
  AnalyticIk ik;
  ik.dof_ = model.dof();
  ik.n_ = static_cast<int>(chain.size());
  RobotData data(model);
  const std::vector<double> zero(model.dof(), 0.0);
  forward_kinematics(model, data, zero);
  for (int i = 0; i < ik.n_; ++i) {
    const Joint& J = model.joints[chain[i]];
    ik.q_index_[i] = J.q_index;
    ik.w_[i] = (data.joint_frames[chain[i]].linear() * J.axis).normalized();
    ik.p_[i] = data.joint_frames[chain[i]].translation();
    ik.limited_[i] = J.type == JointType::kRevolute && J.has_position_limits;
    ik.lo_[i] = J.lower;
    ik.hi_[i] = J.upper;
  }
  ik.home_ = data.link_poses[tip_link] * tip_offset;
  ik.home_inv_ = ik.home_.inverse();
  const auto& w = ik.w_;
  const auto& p = ik.p_;
  constexpr double kParallel = 1e-9, kDegenerate = 1e-3;
  auto meet = [&](int a, int b, Vec3& at) {  // axes a and b intersect (not parallel)
    const Vec3 n = w[a].cross(w[b]);
    if (n.norm() < kDegenerate) return false;
    if (std::abs((p[b] - p[a]).dot(n)) / n.norm() > 1e-9) return false;
    const double s = (p[b] - p[a]).cross(w[b]).dot(n) / n.squaredNorm();
    at = p[a] + s * w[a];
    return true;
  };
  if (ik.n_ == 5) {
    if (w[1].cross(w[2]).norm() > kParallel || w[1].cross(w[3]).norm() > kParallel)
      return fail("joints 2, 3 and 4 are not parallel");
    if (w[0].cross(w[1]).norm() < kDegenerate) return fail("joint 1 is parallel to joint 2");
    if (w[4].cross(w[1]).norm() < kDegenerate) return fail("joint 5 is parallel to joint 4");
    auto across5 = [&](const Vec3& v) { return Vec3(v - w[1].dot(v) * w[1]); };
    if (across5(p[2] - p[1]).norm() < 1e-6 || across5(p[3] - p[2]).norm() < 1e-6)
      return fail("joints 2, 3 and 4 do not form a planar arm (two of their axes coincide)");
    return ik;
  }
  if (ik.n_ == 7) {
    Vec3 s12, s23;
    if (!meet(0, 1, s12) || !meet(1, 2, s23) || (s12 - s23).norm() > 1e-9)
      return fail("axes 1, 2 and 3 do not meet in one point (no spherical shoulder)");
    if (!meet(4, 5, ik.wrist_)) return fail("axes 5 and 6 do not meet");
    ik.shoulder_ = s12;
    if (line_distance(ik.shoulder_, p[3], w[3]) < 1e-6 || line_distance(ik.wrist_, p[3], w[3]) < 1e-6)
      return fail("axis 4 passes through the shoulder or the wrist point");
    ik.home_ = data.link_poses[tip_link] * tip_offset;
    ik.home_inv_ = ik.home_.inverse();
    return ik;
  }
  if (w[1].cross(w[2]).norm() > kParallel || w[1].cross(w[3]).norm() > kParallel) {
    return fail("joints 2, 3 and 4 are not parallel");
  }
  if (w[0].cross(w[1]).norm() < kDegenerate) return fail("joint 1 is parallel to joint 2");
  if (w[4].cross(w[1]).norm() < kDegenerate) return fail("joint 5 is parallel to joint 4");
  if (w[4].cross(w[5]).norm() < kDegenerate) return fail("joints 5 and 6 are parallel");
  if (!meet(4, 5, ik.wrist_)) return fail("axes 5 and 6 do not meet");
  // The elbow: axes 2 and 3 (and 3 and 4) must be distinct lines.
  auto across = [&](const Vec3& v) { return Vec3(v - w[1].dot(v) * w[1]); };
  if (across(p[2] - p[1]).norm() < 1e-6 || across(p[3] - p[2]).norm() < 1e-6) {
    return fail("joints 2, 3 and 4 do not form a planar arm (two of their axes coincide)");
  }
  return ik;
}

Pose AnalyticIk::forward(const Q& q) const {
  Pose T = Pose::Identity();
  for (int i = 0; i < n_; ++i) T = T * screw(w_[i], p_[i], q[i]);
  return T * home_;
}

int AnalyticIk::solve(const Pose& target, std::span<const double> q_seed,
                      std::span<double> out) const {
  if (static_cast<int>(q_seed.size()) != dof_ ||
      out.size() < static_cast<std::size_t>(kMaxSolutions * dof_)) {
    return 0;
  }
  return n_ == 6   ? solve_ur(target, q_seed, out)
         : n_ == 7 ? solve_shoulder7(target, q_seed, out)
                   : solve_5r(target, q_seed, out);
}

int AnalyticIk::keep(Q q, const Pose& target, std::span<const double> q_seed,
                     std::span<double> out, int count) const {
  const Pose F = forward(q);
  if ((F.translation() - target.translation()).norm() > 1e-6) return count;
  if (Eigen::AngleAxisd(F.linear().transpose() * target.linear()).angle() > 1e-6) return count;
  for (int k = 0; k < n_; ++k) {  // nearest to the seed within the limits
    const double seed = q_seed[q_index_[k]];
    double v = seed + wrap(q[k] - seed);
    if (limited_[k]) {
      if (v > hi_[k]) v -= kTwoPi * std::ceil((v - hi_[k]) / kTwoPi);
      if (v < lo_[k]) v += kTwoPi * std::ceil((lo_[k] - v) / kTwoPi);
      if (v < lo_[k] - 1e-12 || v > hi_[k] + 1e-12) return count;
    }
    q[k] = v;
  }
  for (int c = 0; c < count; ++c) {
    double d2 = 0;
    for (int k = 0; k < n_; ++k) {
      const double e = out[c * dof_ + q_index_[k]] - q[k];
      d2 += e * e;
    }
    if (d2 < 1e-18) return count;
  }
  double* dst = out.data() + static_cast<std::size_t>(count) * dof_;
  std::copy(q_seed.begin(), q_seed.end(), dst);
  for (int k = 0; k < n_; ++k) dst[q_index_[k]] = q[k];
  return count + 1;
}

int AnalyticIk::solve_shoulder7(const Pose& target, std::span<const double> q_seed,
                                std::span<double> out) const {
  const double q7 = q_seed[q_index_[6]];
  const double scale = 1 + (home_.translation() - p_[0]).norm();
  const double tol = 1e-9 * scale;
  // G = E1 ... E6.
  const Pose G = target * home_inv_ * screw(w_[6], p_[6], -q7);
  const Pose Gi = G.inverse();
  const Vec3& S = shoulder_;
  const Vec3& W = wrist_;
  // Z = G^-1 S = E6^-1 E5^-1 E4^-1 S: its distance from W fixes q4.
  const Vec3 Z = Gi * S;
  const double delta = (Z - W).norm();
  const Vec3 u = W - p_[3], v = p_[3] - S;
  double q4s[2];
  const int n4 = rotate_to_projection(w_[3], u, v, 0.5 * (delta * delta - v.squaredNorm() - u.squaredNorm()), tol, q4s);
  int count = 0;
  for (int i4 = 0; i4 < n4; ++i4) {
    const double q4 = q4s[i4];
    // E5 E6 Z = E4^-1 S: two rotations about axes meeting at W.
    const Vec3 P = screw(w_[3], p_[3], -q4) * S;
    double q5s[2], q6s[2];
    const int n56 = two_rotations(w_[4], w_[5], Z - W, P - W, tol, q5s, q6s);
    for (int i56 = 0; i56 < n56; ++i56) {
      const Mat3 R456 = rotation(w_[3], q4) * rotation(w_[4], q5s[i56]) * rotation(w_[5], q6s[i56]);
      const Mat3 R123 = G.linear() * R456.transpose();
      // R1 R2 w3 = R123 w3, then q3.
      double q1s[2], q2s[2];
      const int n12 = two_rotations(w_[0], w_[1], w_[2], R123 * w_[2], 1e-9, q1s, q2s);
      for (int i12 = 0; i12 < n12; ++i12) {
        const Mat3 R12 = rotation(w_[0], q1s[i12]) * rotation(w_[1], q2s[i12]);
        Vec3 x = w_[2].unitOrthogonal();
        const auto q3 = rotate_onto(w_[2], x, R12.transpose() * R123 * x);
        if (!q3) continue;
        count = keep({q1s[i12], q2s[i12], *q3, q4, q5s[i56], q6s[i56], q7}, target, q_seed, out,
                     count);
      }
    }
  }
  return count;
}

int AnalyticIk::solve_5r(const Pose& target, std::span<const double> q_seed,
                         std::span<double> out) const {
  const Vec3& h = w_[1];
  const double tol = 1e-9 * (1 + (home_.translation() - p_[0]).norm());
  const Pose TM = target * home_inv_;  // = E1 ... E5
  int count = 0;
  // q1: a point of axis 5 keeps its height along h under joints 2–5.
  double q1s[2];
  const int n1 = rotate_to_projection(w_[0], h, TM * p_[4] - p_[0], h.dot(p_[4] - p_[0]), tol, q1s);
  for (int i1 = 0; i1 < n1; ++i1) {
    const double q1 = q1s[i1];
    const Mat3 Rp = rotation(w_[0], q1).transpose() * TM.linear();  // = Rθ R5
    // q5: Rp^T h = R5^T h (a pose out of the arm's reach fails the FK check below).
    const auto m5 = rotate_onto(w_[4], h, Rp.transpose() * h);
    const double q5 = m5 ? -*m5 : q_seed[q_index_[4]];
    const Mat3 Rt = Rp * rotation(w_[4], q5).transpose();
    const Vec3 u = w_[0].cross(h).normalized();
    const auto theta = rotate_onto(h, u, Rt * u);
    if (!theta) continue;
    const Pose G = screw(w_[0], p_[0], -q1) * TM * screw(w_[4], p_[4], -q5);  // = E2 E3 E4
    count = planar_elbow(G * p_[3], *theta, {q1, 0, 0, 0, q5, 0, 0}, tol, target, q_seed, out, count);
  }
  return count;
}

int AnalyticIk::planar_elbow(const Vec3& z, double theta, Q q, double tol, const Pose& target,
                             std::span<const double> q_seed, std::span<double> out,
                             int count) const {
  const Vec3& h = w_[1];
  const double sign3 = w_[2].dot(h) > 0 ? 1 : -1, sign4 = w_[3].dot(h) > 0 ? 1 : -1;
  auto across = [&](const Vec3& v) { return Vec3(v - h.dot(v) * h); };
  const Vec3 wv = across(p_[2] - p_[1]), uv = across(p_[3] - p_[2]);
  const double delta = across(z - p_[1]).norm();
  double q3s[2];
  const int n3 = rotate_to_projection(
      h, uv, wv, 0.5 * (delta * delta - wv.squaredNorm() - uv.squaredNorm()), tol, q3s);
  for (int i3 = 0; i3 < n3; ++i3) {
    const double a3 = q3s[i3];  // about h; joints 3 and 4 may point against it
    const Vec3 elbow = p_[2] + rotation(h, a3) * (p_[3] - p_[2]);
    const auto q2 = rotate_onto(h, elbow - p_[1], z - p_[1]);
    if (!q2) continue;
    q[1] = *q2;
    q[2] = sign3 * a3;
    q[3] = sign4 * (theta - *q2 - a3);
    count = keep(q, target, q_seed, out, count);
  }
  return count;
}

int AnalyticIk::solve_ur(const Pose& target, std::span<const double> q_seed,
                         std::span<double> out) const {
  const Vec3& h = w_[1];
  const double scale = 1 + (home_.translation() - p_[0]).norm();
  const double tol = 1e-9 * scale;
  const Pose TM = target * home_inv_;  // = E1 ... E6
  const Mat3 RTM = TM.linear();
  int count = 0;

  // q1: the wrist point's height along h is untouched by joints 2–6.
  const Vec3 y = TM * wrist_ - p_[0];
  double q1s[2];
  const int n1 = rotate_to_projection(w_[0], h, y, h.dot(wrist_ - p_[0]), tol, q1s);
  for (int i1 = 0; i1 < n1; ++i1) {
    const double q1 = q1s[i1];
    const Mat3 R1 = rotation(w_[0], q1);
    const Mat3 Rp = R1.transpose() * RTM;  // = Rθ R5 R6, Rθ about h
    // q5: axis 6's component along h is untouched by joints 2–4 and 6.
    double q5s[2];
    const int n5 = rotate_to_projection(w_[4], w_[5], h, h.dot(Rp * w_[5]), 1e-9, q5s);
    for (int i5 = 0; i5 < n5; ++i5) {
      const double q5 = q5s[i5];
      const Mat3 R5 = rotation(w_[4], q5);
      // q6: Rp^T h = R6^T R5^T h.
      const auto m6 = rotate_onto(w_[5], Rp.transpose() * h, R5.transpose() * h);
      const double q6 = m6 ? *m6 : q_seed[q_index_[5]];  // axis 6 ∥ h: q6 is free
      const Mat3 Rt = Rp * rotation(w_[5], q6).transpose() * R5.transpose();
      Vec3 u = w_[0].cross(h);
      u.normalize();
      const auto theta = rotate_onto(h, u, Rt * u);
      if (!theta) continue;
      // q2, q3: G = E1^-1 TM E6^-1 E5^-1 = E2 E3 E4 moves a point of axis 4 by E2 E3 only.
      const Pose G = screw(w_[0], p_[0], -q1) * TM * screw(w_[5], p_[5], -q6) *
                     screw(w_[4], p_[4], -q5);
      count = planar_elbow(G * p_[3], *theta, {q1, 0, 0, 0, q5, q6, 0}, tol, target, q_seed,
                           out, count);
    }
  }
  return count;
}

}  // namespace pickplan::robot
