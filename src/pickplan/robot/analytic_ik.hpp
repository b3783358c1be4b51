#pragma once
// Closed-form inverse kinematics found from the URDF's geometry alone (no DH table, nothing
// per robot), for three arm structures:
// - 6R arms of the Universal Robots family: joints 2, 3 and 4 parallel, axes 5 and 6
//   intersecting. Two shoulder branches (q1), two wrist branches (q5), two elbow branches
//   (q2, q3).
// - 5R arms of the KUKA youBot's kind: joints 2, 3 and 4 parallel, joint 1 not. They reach a
//   pose only when its orientation suits the arm (the approach in the vertical plane through
//   joint 1 for the youBot); two shoulder branches (q1) × two elbow branches (q2, q3).
// - 7R arms of the Franka Panda's kind with the last joint as free parameter: axes 1, 2 and 3
//   through one point (the shoulder), axes 5 and 6 intersecting (the wrist). For a given q7:
//   two elbow branches (q4, from the shoulder–wrist distance), two wrist branches (q5, q6) and
//   two shoulder branches (q1, q2, q3).
// All are product-of-exponentials solutions built from Paden–Kahan subproblems (rotation of a
// vector onto another, rotation to a given projection, two intersecting rotations); up to
// eight solutions per pose (per q7 value), every one verified by forward kinematics.
#include <array>
#include <optional>
#include <span>
#include <string>

#include "pickplan/robot/robot_model.hpp"

namespace pickplan::robot {

class AnalyticIk {
 public:
  static constexpr int kMaxSolutions = 8;

  /// Analyses the chain from the model's root to `tip_link` (with `tip_offset` in that link):
  /// std::nullopt, and the reason in `*why` when given, when it lacks the structure above
  /// (other joint count or types, mimic joints, axes 2–4 not parallel, axes 5 and 6 not
  /// meeting, degenerate shoulder or wrist).
  static std::optional<AnalyticIk> make(const RobotModel& model, int tip_link,
                                        const Pose& tip_offset = Pose::Identity(),
                                        std::string* why = nullptr);

  /// The q indices of the chain's joints, root to tip (5, 6 or 7 of the array used).
  std::span<const int> joints() const { return {q_index_.data(), static_cast<std::size_t>(n_)}; }
  /// The q index of the free joint (7-joint arms: the last), -1 for 6-joint arms.
  int free_joint() const { return n_ == 7 ? q_index_[6] : -1; }
  /// The free joint's limits (7-joint arms).
  double free_lower() const { return lo_[6]; }
  double free_upper() const { return hi_[6]; }

  /// Every solution for the tip at `target` (root frame), written to `out` as full
  /// configurations (solution k at out[k * dof], size ≥ kMaxSolutions × dof): `q_seed` (size
  /// dof) with the chain's joints set (7-joint arms: the free joint keeps the seed's value), each angle moved by multiples of 2π to its value nearest
  /// the seed within the joint's limits. Solutions outside the limits, or whose forward
  /// kinematics misses the target by more than 1 µm / 1 µrad, are left out; duplicates (at
  /// singular poses) are returned once. Returns how many were written. Allocation-free.
  int solve(const Pose& target, std::span<const double> q_seed, std::span<double> out) const;

 private:
  AnalyticIk() = default;
  using Q = std::array<double, 7>;
  Pose forward(const Q& q) const;
  int solve_ur(const Pose& target, std::span<const double> q_seed, std::span<double> out) const;
  int solve_shoulder7(const Pose& target, std::span<const double> q_seed,
                      std::span<double> out) const;
  int solve_5r(const Pose& target, std::span<const double> q_seed, std::span<double> out) const;
  /// Joints 2–4 (parallel): the point z that axis 4 must pass through and their angle sum
  /// theta about joint 2's axis; q holds the other joints. Keeps what verifies.
  int planar_elbow(const Vec3& z, double theta, Q q, double tol, const Pose& target,
                   std::span<const double> q_seed, std::span<double> out, int count) const;
  /// Verifies q against the target, moves it next to the seed within the limits, and appends
  /// it to out unless it is there already; returns the new count.
  int keep(Q q, const Pose& target, std::span<const double> q_seed, std::span<double> out,
           int count) const;

  int dof_ = 0;
  int n_ = 0;  ///< 5, 6 or 7 joints
  std::array<int, 7> q_index_{};
  std::array<Vec3, 7> w_{};  ///< axis directions at q = 0 (root frame)
  std::array<Vec3, 7> p_{};  ///< a point on each axis at q = 0
  std::array<double, 7> lo_{}, hi_{};
  std::array<bool, 7> limited_{};
  Vec3 wrist_{};             ///< where axes 5 and 6 meet (q = 0)
  Vec3 shoulder_{};          ///< 7-joint arms: where axes 1, 2 and 3 meet (q = 0)
  Pose home_ = Pose::Identity();  ///< the tip at q = 0
  Pose home_inv_ = Pose::Identity();
};

}  // namespace pickplan::robot
