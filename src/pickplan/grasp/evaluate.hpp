#pragma once
// Evaluating one grasp: place the hand, close it to contact (hand module), score the
// contacts (quality module).
#include <limits>
#include <optional>
#include <vector>

#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/hand/closing.hpp"
#include "pickplan/quality/epsilon.hpp"

namespace pickplan::grasp {

/// What quality needs to know about the object: the torque centre and radius.
struct ObjectFrameInfo {
  geometry::Vec3 center_of_mass = geometry::Vec3::Zero();  ///< exact if the mesh is solid
  double max_radius = 0;   ///< largest vertex distance from the centre of mass (ρ)
  bool com_exact = false;  ///< false: bounding-box centre (open or broken mesh)
};
ObjectFrameInfo object_frame_info(const geometry::TriangleMesh& mesh);
/// The same with the mesh's validation already done (`solid` = validate_mesh(mesh).solid).
ObjectFrameInfo object_frame_info(const geometry::TriangleMesh& mesh, bool solid);

/// The closing every grasp is scored with (the planners, `grasp eval`, `grasps eval`, the
/// robust ε): pads that give by 0.5 mm — object points within 0.5 mm of a pad's plane at first
/// contact form its contact patch, so a pad meeting a ruled or slightly tilted surface (a
/// faceted handle) holds along the touching strip instead of at one arbitrary end of it
/// (hand::ClosingSettings::patch_tolerance) — and at most 4 points per patch (its widest hull
/// vertices), which keeps the ε search short.
inline hand::ClosingSettings scoring_closing_settings() {
  hand::ClosingSettings c;
  c.patch_tolerance = 5e-4;
  c.max_patch_points = 4;
  return c;
}

struct GraspEvalSettings {
  hand::ClosingSettings closing = scoring_closing_settings();
  quality::QualityNorm norm = quality::QualityNorm::kL1;
  int cone_edges = 8;
  bool compute_volume = true;  ///< wrench-space volume (Qhull): the slow part, off in planners
  /// false: close the hand with its TCP at the given pose (close_hand). true: the pose is where
  /// the approach starts; the hand moves along its z axis to contact first (approach_and_close).
  bool approach = false;
  hand::ApproachSettings approach_settings;
  /// Coulomb μ of every contact instead of the hand's `friction` (e.g. another material pair,
  /// or a perturbed μ in robust_epsilon); must be ≥ 0.
  std::optional<double> friction;
  /// γ (m) of soft-finger contacts instead of the hand's `torsional_friction`; ≥ 0.
  std::optional<double> torsional_friction;
};

struct GraspEvaluation {
  hand::ClosingResult closing;
  std::vector<quality::Contact> contacts;  ///< what quality scored
  quality::QualityResult quality;
  /// Wrench-space volume; NaN = not computed (compute_volume off, or not force closure).
  double volume = std::numeric_limits<double>::quiet_NaN();
  /// True when the hand does not collide, at least two fingers touch and it is force closure.
  bool valid = false;
};

GraspEvaluation evaluate_grasp(const hand::HandModel& hand, const geometry::TriangleMesh& object,
                               const geometry::MeshBvh& bvh, const ObjectFrameInfo& info,
                               const hand::Pose& tcp_in_object, const GraspEvalSettings& settings,
                               quality::QualityWorkspace& ws);

/// Scores a closing that was already simulated (what evaluate_grasp does after close_hand).
/// With epsilon = false only force closure is decided (quality::is_force_closure, faster:
/// planners skip ε for grasps they will drop as duplicates); quality.epsilon stays 0.
GraspEvaluation score_closing(const hand::HandModel& hand, const ObjectFrameInfo& info,
                              hand::ClosingResult closing, const GraspEvalSettings& settings,
                              quality::QualityWorkspace& ws, bool epsilon = true);

}  // namespace pickplan::grasp
