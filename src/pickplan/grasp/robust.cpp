#include "pickplan/grasp/robust.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <string>
#include <thread>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/rng.hpp"

namespace pickplan::grasp {
namespace {

constexpr std::uint8_t kDone = 1, kValid = 2, kCollision = 4;

// The splitmix64 finaliser: a bijective 64-bit mix.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

struct PoseError {
  Vec3 t = Vec3::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
};

// Always draws 7 normals (translation, axis, angle) so the stream does not depend on σ.
PoseError draw_pose_error(Rng& rng, double position_sigma, double rotation_sigma) {
  PoseError e;
  Vec3 z;
  for (int k = 0; k < 3; ++k) z[k] = rng.normal();
  e.t = position_sigma * z;
  for (int k = 0; k < 3; ++k) z[k] = rng.normal();
  const double n = z.norm();
  const Vec3 axis = n > 1e-12 ? Vec3(z / n) : Vec3(Vec3::UnitX());
  const double angle = rotation_sigma * rng.normal();
  if (angle != 0) e.R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  return e;
}

void check_sigma(double v, const char* field) {
  if (!std::isfinite(v) || v < 0) {
    throw InputError(std::string("RobustSettings.") + field + " = " + std::to_string(v) +
                     ": must be a finite number ≥ 0 (0 turns that error off)");
  }
}

void check(const RobustSettings& s) {
  check_sigma(s.position_sigma, "position_sigma");
  check_sigma(s.rotation_sigma, "rotation_sigma");
  check_sigma(s.friction_sigma, "friction_sigma");
  if (s.samples < 1 || s.samples > 1000000) {
    throw InputError("RobustSettings.samples = " + std::to_string(s.samples) +
                     ": must be in 1 … 1000000 (default 25)");
  }
  if (s.threads < 1 || s.threads > 256) {
    throw InputError("RobustSettings.threads = " + std::to_string(s.threads) +
                     ": must be in 1 … 256");
  }
  if (std::isnan(s.time_budget_s)) {
    throw InputError("RobustSettings.time_budget_s is NaN: give seconds (infinity = no budget)");
  }
}

}  // namespace

std::uint64_t robust_sample_seed(std::uint64_t seed, int index) {
  return mix64(seed ^ mix64(static_cast<std::uint64_t>(index) + 0x9e3779b97f4a7c15ULL));
}

RobustSample robust_sample(const hand::Pose& T, const ObjectFrameInfo& info, double mu,
                           double gamma, const RobustSettings& s, int index) {
  Rng rng(robust_sample_seed(s.seed, index));
  const PoseError dh = draw_pose_error(rng, s.perturb_hand ? s.position_sigma : 0,
                                       s.perturb_hand ? s.rotation_sigma : 0);
  const PoseError dob = draw_pose_error(rng, s.perturb_object ? s.position_sigma : 0,
                                        s.perturb_object ? s.rotation_sigma : 0);
  const double dmu = (s.perturb_friction ? s.friction_sigma : 0) * rng.normal();

  RobustSample out;
  // T·Δh: rotate about the TCP origin, translate along the TCP axes.
  Eigen::Matrix3d R = T.linear() * dh.R;
  Vec3 p = T.translation() + T.linear() * dh.t;
  // Δo⁻¹(x) = R_oᵀ(x − c − t_o) + c, written as x + [R_oᵀ(d − t_o) − d] with d = x − c so
  // that a zero error leaves x bit-identical.
  const Vec3 d = p - info.center_of_mass;
  p += dob.R.transpose() * (d - dob.t) - d;
  R = dob.R.transpose() * R;
  out.tcp_in_object.linear() = R;
  out.tcp_in_object.translation() = p;
  out.friction = std::max(0.0, mu + dmu);
  out.torsional_friction = mu > 0 ? gamma * (out.friction / mu) : gamma;
  return out;
}

namespace {

// The result's figures over the finished samples 0 … k−1 (those before the first one the
// budget left undone), summed in index order.
RobustResult summarize_finished(const RobustWorkspace& ws, const RobustSettings& s) {
  const std::size_t n = static_cast<std::size_t>(s.samples);
  std::size_t k = 0;
  while (k < n && (ws.flags[k] & kDone)) ++k;
  RobustResult r;
  r.seed = s.seed;
  r.requested_samples = s.samples;
  r.samples = static_cast<int>(k);
  r.status = k == n ? Status::kOk : Status::kTimeout;
  if (k > 0) {
    double sum = 0;
    r.min_epsilon = std::numeric_limits<double>::infinity();
    r.max_epsilon = 0;
    for (std::size_t i = 0; i < k; ++i) {
      const double e = ws.epsilon[i];
      sum += e;
      r.min_epsilon = std::min(r.min_epsilon, e);
      r.max_epsilon = std::max(r.max_epsilon, e);
      r.force_closure_samples += (ws.flags[i] & kValid) != 0;
      r.collision_samples += (ws.flags[i] & kCollision) != 0;
    }
    const double kd = static_cast<double>(k);
    r.mean_epsilon = sum / kd;
    double var = 0;
    for (std::size_t i = 0; i < k; ++i) {
      const double d = ws.epsilon[i] - r.mean_epsilon;
      var += d * d;
    }
    r.std_epsilon = std::sqrt(var / kd);
    r.fc_fraction = r.force_closure_samples / kd;
    if (s.keep_samples) r.sample_epsilon.assign(ws.epsilon.begin(), ws.epsilon.begin() + k);
  }
  return r;
}

}  // namespace

RobustResult robust_epsilon(const hand::HandModel& hand, const geometry::TriangleMesh& object,
                            const geometry::MeshBvh& bvh, const ObjectFrameInfo& info,
                            const hand::Pose& tcp_in_object, const GraspEvalSettings& eval,
                            const RobustSettings& s, RobustWorkspace& ws) {
  check(s);
  if (!tcp_in_object.matrix().allFinite()) {
    throw InputError("robust_epsilon: the TCP pose has NaN/Inf entries");
  }
  const Stopwatch clock;
  const Deadline deadline(s.time_budget_s);
  const double mu = eval.friction.value_or(hand.friction);
  const double gamma = eval.torsional_friction.value_or(hand.torsional_friction);
  if (!std::isfinite(mu) || mu < 0 || !std::isfinite(gamma) || gamma < 0) {
    throw InputError("robust_epsilon: friction μ = " + std::to_string(mu) +
                     ", γ = " + std::to_string(gamma) + " (hand '" + hand.name +
                     "' or GraspEvalSettings): both must be finite and ≥ 0");
  }
  const auto n = static_cast<std::size_t>(s.samples);
  const int threads = std::min(s.threads, s.samples);
  if (ws.quality.size() < static_cast<std::size_t>(threads)) ws.quality.resize(threads);
  ws.epsilon.assign(n, 0.0);
  ws.flags.assign(n, 0);

  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](int t) {
    GraspEvalSettings es = eval;
    es.compute_volume = false;
    quality::QualityWorkspace& qws = ws.quality[t];
    try {
      for (;;) {
        if (stop.load(std::memory_order_relaxed)) return;
        const int i = next.fetch_add(1, std::memory_order_relaxed);
        if (i >= s.samples) return;
        if (deadline.expired()) {
          stop = true;
          return;
        }
        const RobustSample smp = robust_sample(tcp_in_object, info, mu, gamma, s, i);
        es.friction = smp.friction;
        es.torsional_friction = smp.torsional_friction;
        const GraspEvaluation e =
            evaluate_grasp(hand, object, bvh, info, smp.tcp_in_object, es, qws);
        std::uint8_t f = kDone;
        if (e.valid) {
          f |= kValid;
          ws.epsilon[i] = e.quality.epsilon;
        }
        if (e.closing.collision) f |= kCollision;
        ws.flags[i] = f;
      }
    } catch (...) {
      const std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
      stop = true;
    }
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);

  RobustResult r = summarize_finished(ws, s);
  r.time_s = clock.seconds();
  return r;
}

RobustResult robust_epsilon(const hand::HandModel& hand, const geometry::TriangleMesh& object,
                            const geometry::MeshBvh& bvh, const ObjectFrameInfo& info,
                            const hand::Pose& tcp_in_object, const GraspEvalSettings& eval,
                            const RobustSettings& settings) {
  RobustWorkspace ws;
  return robust_epsilon(hand, object, bvh, info, tcp_in_object, eval, settings, ws);
}

void store_robust(const RobustResult& r, GraspQuality& q) {
  q.robust_epsilon = r.mean_epsilon;
  q.robust_samples = r.samples;
}

}  // namespace pickplan::grasp
