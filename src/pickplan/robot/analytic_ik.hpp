#pragma once
// Closed-form inverse kinematics for 6R arms of the Universal Robots family, found from the
// URDF's geometry alone (no DH table, nothing per robot): six revolute joints from the root to
// the tip whose joints 2, 3 and 4 are parallel and whose axes 5 and 6 intersect. The solution
// is the product-of-exponentials one built from Paden–Kahan subproblems (rotation of a vector
// onto another, rotation to a given projection): two shoulder branches (q1), two wrist
// branches (q5), and two elbow branches (q2, q3), up to eight solutions per pose, every one
// verified by forward kinematics before it is returned.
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

  /// The q indices of the six joints, root to tip.
  const std::array<int, 6>& joints() const { return q_index_; }

  /// Every solution for the tip at `target` (root frame), written to `out` as full
  /// configurations (solution k at out[k * dof], size ≥ kMaxSolutions × dof): `q_seed` (size
  /// dof) with the six joints set, each angle moved by multiples of 2π to its value nearest
  /// the seed within the joint's limits. Solutions outside the limits, or whose forward
  /// kinematics misses the target by more than 1 µm / 1 µrad, are left out; duplicates (at
  /// singular poses) are returned once. Returns how many were written. Allocation-free.
  int solve(const Pose& target, std::span<const double> q_seed, std::span<double> out) const;

 private:
  AnalyticIk() = default;
  Pose forward(const std::array<double, 6>& q) const;

  int dof_ = 0;
  std::array<int, 6> q_index_{};
  std::array<Vec3, 6> w_{};  ///< axis directions at q = 0 (root frame)
  std::array<Vec3, 6> p_{};  ///< a point on each axis at q = 0
  std::array<double, 6> lo_{}, hi_{};
  std::array<bool, 6> limited_{};
  Vec3 wrist_{};             ///< where axes 5 and 6 meet (q = 0)
  Pose home_ = Pose::Identity();  ///< the tip at q = 0
  Pose home_inv_ = Pose::Identity();
};

}  // namespace pickplan::robot
