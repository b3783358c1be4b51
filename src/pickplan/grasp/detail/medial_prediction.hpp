#pragma once
#include <Eigen/Core>
#include <string>

#include "pickplan/grasp/detail/medial_jaw.hpp"
#include "pickplan/quality/epsilon.hpp"

namespace pickplan::grasp::detail {

// ---- Articulated hands: the driver's approach and closing, run as the pre-check -------------
//
// A virtual jaw (fingers merged per side) predicts neither where the approach stops nor where
// the fingers land: on a small part fingers 1 and 2 (beside the closing line) slide past its
// sides, the palm touches first at another depth, the capsules meet the part low on the
// proximal links. So the medial planners' pre-check for articulated hands runs the hand
// module's approach and closing (hand::approach_and_close, the one closing simulation) from
// just outside the object's bounding sphere along the candidate's approach line, and scores
// the contacts with the driver's force closure test (grasp::score_closing) at μ ×
// fc_friction_fraction. Where the approach stops becomes the candidate's depth, so the driver,
// starting its standoff behind it, meets the same touch.
struct ClosingModel {
  bool ok = false;  // the hand closes by articulated (non-prismatic) joints from this preshape
  std::string preshape;
  double forward_reach = 0;  // m: the farthest hand box ahead of the TCP (z, TCP frame)
  double front_span = 0;     // m: forward_reach − the rearmost front face of a box (the palm's)
};

// Scratch state of a closing prediction.
struct ClosingPrediction {
  std::vector<quality::Contact> contacts;  // the predicted contacts (of the last prediction)
  quality::QualityWorkspace ws;
};

enum class PredictFail { kNone, kApproach, kFingers, kNotFc };

ClosingModel closing_model(const HandModel& hand, const std::string& preshape);

// Runs approach_and_close for the TCP frame (X, Y, Z) whose approach line passes `start`, and
// tests the contacts for force closure with Coulomb μ `friction`. `depth` gets the TCP depth
// (along Z past `start`) where the approach touched.
PredictFail predict_closing(const ObjectContext& obj, const HandModel& hand, const ClosingModel& m,
                            ClosingPrediction& w, const Vec3& start, const Vec3& X, const Vec3& Y,
                            const Vec3& Z, double friction, double& depth);

}  // namespace pickplan::grasp::detail
