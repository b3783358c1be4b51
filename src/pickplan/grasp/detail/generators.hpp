#pragma once
// What the built-in generators share, and their factories (generator_registry.cpp lists them).
#include <memory>
#include <string>
#include <vector>

#include "pickplan/grasp/generator.hpp"
#include "pickplan/quality/contact.hpp"

namespace pickplan::grasp::detail {

/// Cheap free-space test for a hand placed with its TCP at `centre` (inside the object): rays
/// backwards along -approach from the two finger positions (centre ± half_width · closing, from
/// just past the fingertips) and from where the centre ray leaves the object, each over
/// `clearance`. True when none hits: the palm and fingers likely do not start in collision.
bool approach_clear(const ObjectContext& object, const Vec3& centre, const Vec3& approach,
                    const Vec3& closing, double half_width, double clearance);

/// What the medial planners' pre-check for articulated hands (medial.cpp, ClosingModel)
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

/// Settings checks for the generators' constructors: InputError naming the planner and the
/// field unless `value` is finite (check_finite) or finite and positive (check_positive).
void check_finite(const char* planner, const char* field, double value);
void check_positive(const char* planner, const char* field, double value);

// The built-in generators' factories (generator_registry.cpp lists them).
GeneratorFactory surface_normal_factory();
GeneratorFactory antipodal_factory();
GeneratorFactory primitives_factory();
GeneratorFactory medial_factory();
GeneratorFactory medial_grid_factory();

}  // namespace pickplan::grasp::detail
