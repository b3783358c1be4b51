#pragma once
// The medial planners' pre-check for articulated hands (the driver's approach and closing), for
// diagnostics and tests; the planners run the same code (grasp/medial_prediction.cpp).
#include <string>
#include <vector>

#include "pickplan/grasp/generator.hpp"
#include "pickplan/quality/contact.hpp"

namespace pickplan::grasp {

/// What the medial planners' pre-check for articulated hands (grasp/medial_prediction.cpp) finds
/// for one candidate closed from `preshape`: where the driver's approach from behind stops (TCP
/// depth along the approach from the start point) and the contacts of the closed hand (inward
/// normals, the hand's μ). For diagnostics and tests; the generators use the same code.
struct PredictedClosing {
  bool modelled = false;  ///< the hand closes by revolute joints (parallel jaws: not predicted)
  enum class Fail { kNone, kApproach, kFingers, kNotFc } fail = Fail::kNone;
  double depth = 0;
  std::vector<quality::Contact> contacts;
};
PredictedClosing predict_articulated_closing(const ObjectContext& object,
                                             const hand::HandModel& hand,
                                             const std::string& preshape,
                                             const GraspCandidate& candidate);

}  // namespace pickplan::grasp
