#pragma once
// Contacts and their wrenches: the input of every grasp quality measure.
//
// Model (documented in docs/quality.md):
//  - a point contact with Coulomb friction transmits forces in the cone ‖f_t‖ ≤ μ f_n,
//    linearised by `cone_edges` unit-normal-force generators n + μ(cos θ t₁ + sin θ t₂);
//  - a soft-finger contact also transmits a torque about the normal, |τ_n| ≤ γ f_n, where γ
//    (metres) is `torsional_friction`; the linear limit ‖f_t‖/μ + |τ_n|/γ ≤ f_n adds the two
//    generators n ± (γ/ρ)·[0; n] (pure torsion) to the cone's;
//  - a flat pad on a flat face is a patch: the hand module reports it as several point
//    contacts over the overlap, which together resist torques;
//  - torques are divided by ρ, the object's largest radius from its centre of mass
//    (GraspIt's convention), so forces and torques are comparable.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace pickplan::quality {

using Vec3 = Eigen::Vector3d;
using Wrench = Eigen::Matrix<double, 6, 1>;

enum class ContactModel : std::uint8_t {
  kPointWithFriction,  ///< Coulomb friction cone
  kSoftFinger,         ///< friction cone + torsional friction about the normal
};

struct Contact {
  Vec3 point = Vec3::Zero();    ///< on the object's surface, object frame (m)
  Vec3 normal = Vec3::UnitZ();  ///< unit, pointing INTO the object (direction of push)
  double friction = 0.5;        ///< Coulomb μ ≥ 0
  ContactModel model = ContactModel::kPointWithFriction;
  double torsional_friction = 0;  ///< γ (m) for soft fingers: |τ_n| ≤ γ f_n
  /// Direction of the first friction-cone edge (projected onto the tangent plane). Zero:
  /// n × (point − torque_center), which moves with the grasp, so ε is invariant under rigid
  /// motions; when that vanishes (normal through the centre) the world axis least aligned
  /// with n is used, which is not invariant: hands set this from their own frame.
  Vec3 tangent = Vec3::Zero();
};

struct WrenchSpaceSettings {
  int cone_edges = 8;                 ///< friction cone linearisation, ≥ 3
  Vec3 torque_center = Vec3::Zero();  ///< the object's centre of mass (object frame)
  double torque_radius = 1.0;         ///< ρ > 0: torques are divided by it
};

/// Appends the wrench generators of every contact to `out` (cleared first) and the start of
/// each contact's generators to `offsets` (size contacts + 1). Allocation-free once the
/// vectors have capacity. Throws InputError for non-finite input, a zero normal, μ < 0,
/// γ < 0, cone_edges < 3 or ρ ≤ 0.
void build_wrench_generators(std::span<const Contact> contacts, const WrenchSpaceSettings& s,
                             std::vector<Wrench>& out, std::vector<std::uint32_t>& offsets);

}  // namespace pickplan::quality
