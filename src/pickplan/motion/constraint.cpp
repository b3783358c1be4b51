#include "pickplan/motion/constraint.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace pickplan::motion {
namespace {

robot::Vec3 rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace

robot::Vec3 orientation_error(const robot::RobotModel& model, robot::RobotData& data,
                              const OrientationConstraint& c, std::span<const double> q) {
  robot::forward_kinematics(model, data, q);
  return rotation_vector(c.target.linear().transpose() * data.link_poses[c.link].linear());
}

/// A checker rejecting states outside the constraint, then asking the wrapped one.
class ConstraintChecker final : public collision::CollisionChecker {
 public:
  ConstraintChecker(collision::CollisionChecker& inner, ConstrainedContext& owner)
      : CollisionChecker(inner.dof()), inner_(inner), owner_(owner) {}
  std::string describe_collision(std::span<const double> q) override {
    const std::string v = owner_.violation(q);
    return v.empty() ? inner_.describe_collision(q) : "orientation constraint: " + v;
  }
  bool certifies_motions() const override { return inner_.certifies_motions(); }

 protected:
  bool do_in_collision(std::span<const double> q) override {
    return !owner_.satisfied(q) || inner_.in_collision(q);
  }
  void do_in_collision_batch(std::span<const double> qs, std::span<std::uint8_t> out) override {
    inner_.in_collision_batch(qs, out);
    const std::size_t n = static_cast<std::size_t>(dof());
    for (std::size_t i = 0; i < out.size(); ++i)
      if (!out[i] && !owner_.satisfied(qs.subspan(i * n, n))) out[i] = 1;
  }
  // Collisions only: the constraint between checked states is kept by the margin.
  collision::CertifyResult do_certify_motion(std::span<const double> a, std::span<const double> b,
                                             const collision::CertifySettings& settings,
                                             collision::MotionProver* fallback) override {
    return inner_.certify_motion(a, b, settings, fallback);
  }

 private:
  collision::CollisionChecker& inner_;
  ConstrainedContext& owner_;
};

struct ConstrainedContext::Impl {
  const robot::RobotModel& model;
  OrientationConstraint c;
  std::vector<int> active;
  double margin = 0;
  robot::RobotData data;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  std::unique_ptr<ConstraintChecker> checker, exact;
  robot::Vec3 limit() const {
    return (c.tolerance.array() - margin).max(0.0).matrix();
  }
};

ConstrainedContext::ConstrainedContext(const PlanningContext& ctx, const OrientationConstraint& c,
                                       std::span<const int> active_joints, double resolution)
    : impl_(std::make_unique<Impl>(Impl{*ctx.model, c, {}, 0, robot::RobotData(*ctx.model), {}, {}, {}})),
      ctx_(ctx) {
  if (active_joints.empty())
    for (int j = 0; j < ctx.model->dof(); ++j) impl_->active.push_back(j);
  else
    impl_->active.assign(active_joints.begin(), active_joints.end());
  impl_->margin = 0.5 * std::sqrt(static_cast<double>(impl_->active.size())) * resolution;
  impl_->checker = std::make_unique<ConstraintChecker>(*ctx.checker, *this);
  ctx_.checker = impl_->checker.get();
  ctx_.constraint = this;
  if (ctx.exact) {
    impl_->exact = std::make_unique<ConstraintChecker>(*ctx.exact, *this);
    ctx_.exact = impl_->exact.get();
  }
}

ConstrainedContext::~ConstrainedContext() = default;

double ConstrainedContext::margin() const { return impl_->margin; }

bool ConstrainedContext::satisfied(std::span<const double> q) {
  const robot::Vec3 e = orientation_error(impl_->model, impl_->data, impl_->c, q);
  const robot::Vec3 lim = impl_->limit();
  for (int k = 0; k < 3; ++k)
    if (impl_->c.tolerance[k] < std::numbers::pi && std::abs(e[k]) > lim[k]) return false;
  return true;
}

std::string ConstrainedContext::violation(std::span<const double> q) {
  const robot::Vec3 e = orientation_error(impl_->model, impl_->data, impl_->c, q);
  const robot::Vec3 lim = impl_->limit();
  std::string out;
  for (int k = 0; k < 3; ++k) {
    if (impl_->c.tolerance[k] >= std::numbers::pi || std::abs(e[k]) <= lim[k]) continue;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%c %.2f° > %.2f°", out.empty() ? "" : ", ", "xyz"[k],
                  std::abs(e[k]) * 180 / std::numbers::pi, lim[k] * 180 / std::numbers::pi);
    out += buf;
  }
  return out;
}

bool ConstrainedContext::project(std::span<double> q) {
  Impl& m = *impl_;
  const Eigen::Matrix3d Rt = m.c.target.linear().transpose();
  std::vector<int> axes;
  for (int k = 0; k < 3; ++k)
    if (m.c.tolerance[k] < std::numbers::pi) axes.push_back(k);
  if (axes.empty()) return true;
  const int na = static_cast<int>(m.active.size());
  for (int it = 0; it < 20; ++it) {
    if (satisfied(q)) return true;  // FK of q is in m.data now
    const robot::Vec3 e = rotation_vector(Rt * m.data.link_poses[m.c.link].linear());
    robot::jacobian(m.model, m.data, m.c.link, robot::Vec3::Zero(), m.J);
    // Rows: the constrained axes of the angular velocity in the target frame; columns: the
    // active joints. Small errors: d e ≈ Rt ω dt.
    Eigen::MatrixXd A(axes.size(), na);
    Eigen::VectorXd r(axes.size());
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Jw = Rt * m.J.bottomRows<3>();
    for (std::size_t i = 0; i < axes.size(); ++i) {
      for (int j = 0; j < na; ++j) A(i, j) = Jw(axes[i], m.active[j]);
      r[i] = e[axes[i]];
    }
    const Eigen::MatrixXd AAt = A * A.transpose() + 1e-4 * Eigen::MatrixXd::Identity(axes.size(), axes.size());
    const Eigen::VectorXd dq = -A.transpose() * AAt.ldlt().solve(r);
    for (int j = 0; j < na; ++j) {
      const int qi = m.active[j];
      const robot::Joint& J = m.model.joints[m.model.q_joints[qi]];
      double v = q[qi] + dq[j];
      if (J.has_position_limits && J.type != robot::JointType::kContinuous)
        v = std::clamp(v, J.lower, J.upper);
      q[qi] = v;
    }
  }
  return satisfied(q);
}

}  // namespace pickplan::motion
