#pragma once
// Robust ε: the mean Ferrari–Canny ε of a grasp under sampled errors of the hand pose, the
// object pose and the friction coefficient. Every sample re-runs the closing simulation at
// the perturbed pose (the fingers re-close on the object) and re-scores the new contacts, so a
// grasp whose contacts slip off an edge under a few millimetres of error scores low even when
// its nominal ε is high.
//
// Perturbation model of sample i (all draws from Rng(sample_seed(seed, i)), in this order):
//  - hand error Δh, in the TCP frame: translation t_h with each axis ~ N(0, position_sigma²)
//    (per axis, not within a ball: the offset's RMS length is √3·σ), rotation about the TCP
//    origin by an angle ~ N(0, rotation_sigma²) about a uniformly random unit axis.
//    The TCP actually ends at T·Δh (T: the commanded TCP pose in the object frame).
//  - object error Δo, in the object frame, the same distribution but rotating about the
//    object's centre of mass c (ObjectFrameInfo::center_of_mass): x ↦ R_o(x − c) + c + t_o.
//    The object lies at Δo instead of where it was expected; the hand does not know, so the
//    hand pose relative to the object becomes Δo⁻¹·T·Δh. The mesh itself is not moved.
//  - friction: μ' = max(0, μ + N(0, friction_sigma²)), one draw per sample applied to every
//    contact (a material error, not per-contact noise); soft-finger torsional friction scales
//    with it, γ' = γ·μ'/μ (γ unchanged when μ = 0).
// For a rigid hand–object pair only the relative pose matters, so the two errors compose into
// one relative error Δo⁻¹·T·Δh. Both are still sampled, independently, because they differ
// where they rotate: a hand rotation turns the fingers about the TCP (between the fingertips),
// an object rotation turns the object about its centre of mass, which also shifts the grasp
// point relative to the object by (R_o − I)(p − c), a lever arm a TCP-centred error lacks.
// With both on, the relative translation has per-axis variance ≈ 2σ² (plus the lever arm).
// perturb_object = false keeps only the hand error (the stream of draws stays the same, so the
// hand errors of sample i do not change).
//
// Scoring: a sample contributes its ε when it is a valid grasp (GraspEvaluation::valid: the
// opened hand does not collide with the object, at least two fingers touch, force closure);
// otherwise it contributes 0. Deterministic: the same inputs and seed give bit-identical
// results for any thread count (sample i depends only on (seed, i); sums run in index order).
#include <cstdint>
#include <limits>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/grasp/grasp.hpp"

namespace pickplan::grasp {

struct RobustSettings {
  double position_sigma = 0.005;  ///< m, σ per axis of the hand and object translation errors
  double rotation_sigma = 0.05;   ///< rad, σ of the rotation angles (random axis)
  double friction_sigma = 0.1;    ///< σ_μ of the friction error (absolute, μ' clamped at 0)
  int samples = 25;               ///< perturbed samples, 1 … 1,000,000
  std::uint64_t seed = 0;         ///< recorded in the result
  bool perturb_hand = true;       ///< sample the hand pose error Δh
  bool perturb_object = true;     ///< sample the object pose error Δo
  bool perturb_friction = true;   ///< sample μ'
  int threads = 1;                ///< worker threads, 1 … 256; the result does not depend on it
  /// Wall-clock budget (s) for the whole call, checked between samples; infinite or ≤ 0 = none
  /// (core/deadline.hpp). When it runs out the result covers the samples 0 … k−1 finished so
  /// far (status kTimeout).
  double time_budget_s = std::numeric_limits<double>::infinity();
  bool keep_samples = false;  ///< fill RobustResult::sample_epsilon
};

/// One sample's perturbation (what robust_epsilon evaluates).
struct RobustSample {
  hand::Pose tcp_in_object = hand::Pose::Identity();  ///< Δo⁻¹·T·Δh
  double friction = 0;                                ///< μ'
  double torsional_friction = 0;                      ///< γ'
};

struct RobustResult {
  Status status = Status::kOk;  ///< kTimeout: the budget ran out before every sample was done
  double mean_epsilon = 0;      ///< robust ε: mean over samples, invalid samples count as 0
  double fc_fraction = 0;       ///< fraction of valid (force-closure) samples
  double min_epsilon = 0;       ///< over all samples (0 if any sample is invalid)
  double max_epsilon = 0;
  double std_epsilon = 0;  ///< population standard deviation (÷ N)
  int samples = 0;         ///< samples behind the figures (< requested on timeout)
  int requested_samples = 0;
  int force_closure_samples = 0;
  int collision_samples = 0;  ///< samples whose opened hand already intersects the object
  std::uint64_t seed = 0;     ///< the seed used
  double time_s = 0;
  std::vector<double> sample_epsilon;  ///< per sample (only with keep_samples)
};

/// Scratch memory reused across calls: one quality workspace per thread and the per-sample
/// buffers. Not shared between concurrent calls.
class RobustWorkspace {
 public:
  std::vector<quality::QualityWorkspace> quality;
  std::vector<double> epsilon;
  std::vector<std::uint8_t> flags;  ///< per sample: done, valid, collision bits
};

/// The seed of sample `index` (a hash of both; samples are independent streams).
std::uint64_t robust_sample_seed(std::uint64_t seed, int index);

/// Sample `index`'s perturbed TCP pose and friction (the model above). `nominal_friction` μ
/// and `nominal_torsional` γ are the hand's (or the evaluation override).
RobustSample robust_sample(const hand::Pose& tcp_in_object, const ObjectFrameInfo& info,
                           double nominal_friction, double nominal_torsional,
                           const RobustSettings& settings, int index);

/// Robust ε of the grasp with the TCP at `tcp_in_object`: `settings.samples` perturbed
/// closings + ε (with `eval`'s closing and quality settings; the volume is never computed).
/// Throws InputError for bad settings (negative or non-finite σ, samples or threads out of
/// range, a NaN budget) and whatever evaluate_grasp throws (unknown preshape, ...).
RobustResult robust_epsilon(const hand::HandModel& hand, const geometry::TriangleMesh& object,
                            const geometry::MeshBvh& bvh, const ObjectFrameInfo& info,
                            const hand::Pose& tcp_in_object, const GraspEvalSettings& eval,
                            const RobustSettings& settings, RobustWorkspace& ws);
RobustResult robust_epsilon(const hand::HandModel& hand, const geometry::TriangleMesh& object,
                            const geometry::MeshBvh& bvh, const ObjectFrameInfo& info,
                            const hand::Pose& tcp_in_object, const GraspEvalSettings& eval = {},
                            const RobustSettings& settings = {});

/// Writes the robust figures into a Grasp record's quality.
void store_robust(const RobustResult& r, GraspQuality& q);

}  // namespace pickplan::grasp
