#pragma once
// Factories of the registered generators (generator.cpp's registry uses them).
#include <memory>

#include "pickplan/grasp/generator.hpp"

namespace pickplan::grasp::detail {

/// Cheap free-space test for a hand placed with its TCP at `centre` (inside the object): rays
/// backwards along -approach from the two finger positions (centre ± half_width · closing, from
/// just past the fingertips) and from where the centre ray leaves the object, each over
/// `clearance`. True when none hits: the palm and fingers likely do not start in collision.
bool approach_clear(const ObjectContext& object, const Vec3& centre, const Vec3& approach,
                    const Vec3& closing, double half_width, double clearance);

std::unique_ptr<CandidateGenerator> make_surface_normal();
std::unique_ptr<CandidateGenerator> make_antipodal();
std::unique_ptr<CandidateGenerator> make_primitives();
std::unique_ptr<CandidateGenerator> make_medial();
std::unique_ptr<CandidateGenerator> make_medial_grid();

}  // namespace pickplan::grasp::detail
