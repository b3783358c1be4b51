#pragma once
// The medial planners' closing prediction for articulated hands, for diagnostics and tests
// (bench_grasps compares it with the driver's closing); the planners' pre-checks run the same
// code (grasp/medial_prediction.cpp).
#include <string>
#include <vector>

#include "pickplan/grasp/generator.hpp"
#include "pickplan/quality/contact.hpp"

namespace pickplan::grasp {

/// What the medial planners' pre-check for articulated hands (ClosingModel in grasp/medial_prediction.cpp)
/// predicts for one candidate closed from `preshape`: where the approach from behind stops (TCP
/// depth along the approach from the start point) and the contacts of the closed hand (inward
/// normals, the hand's μ). For diagnostics and tests; the generators use the same code.
struct PredictedClosing {
  bool modelled = false;  ///< the hand has revolute capsule fingers (else nothing is predicted)
  enum class Fail { kNone, kApproach, kFingers, kNotFc } fail = Fail::kNone;
  double depth = 0;
  std::vector<quality::Contact> contacts;
};
PredictedClosing predict_articulated_closing(const ObjectContext& object,
                                             const hand::HandModel& hand,
                                             const std::string& preshape,
                                             const GraspCandidate& candidate);

}  // namespace pickplan::grasp
