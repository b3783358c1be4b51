#pragma once
// What the built-in generators share, and their factories (generator_registry.cpp lists them).
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "pickplan/core/rng.hpp"
#include "pickplan/grasp/generator.hpp"

namespace pickplan::grasp::detail {

/// Cheap free-space test for a hand placed with its TCP at `centre` (inside the object): rays
/// backwards along -approach from the two finger positions (centre ± half_width · closing, from
/// just past the fingertips) and from where the centre ray leaves the object, each over
/// `clearance`. True when none hits: the palm and fingers likely do not start in collision.
bool approach_clear(const ObjectContext& object, const Vec3& centre, const Vec3& approach,
                    const Vec3& closing, double half_width, double clearance);

/// `v` turned by `angle` about `axis` (any length but zero).
inline Vec3 rotate_about(const Vec3& v, const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()) * v;
}

/// A unit vector perpendicular to `d` (unit), uniformly random around it, drawn from `rng`.
Vec3 random_perpendicular(const Vec3& d, Rng& rng);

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
