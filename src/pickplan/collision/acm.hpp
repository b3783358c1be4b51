#pragma once
// Self-collision matrix generation (the MoveIt Setup Assistant's job): sample joint
// configurations and find link pairs that need no self-collision check.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/collision/checker.hpp"

namespace pickplan::collision {

enum class AcmReason {
  kAdjacent,  ///< joined by a joint (through links without geometry)
  kDefault,   ///< in collision at the default configuration (zeros, clamped to the limits)
  kAlways,    ///< in collision in at least `always_fraction` of the samples
  kNever,     ///< in collision in none of the samples
};
/// "Adjacent", "Default", "Always", "Never" (the SRDF reason strings).
std::string_view to_string(AcmReason r);

struct AcmEntry {
  int link_a = -1, link_b = -1;  ///< link indices, link_a < link_b
  AcmReason reason = AcmReason::kNever;
  int collisions = 0;  ///< samples in which the pair collided
};

struct AcmSettings {
  int samples = 10000;
  std::uint64_t seed = 0;
  double always_fraction = 0.95;
  /// Called now and then with (samples done, total); may be empty.
  std::function<void(int, int)> progress;
};

struct AcmResult {
  std::vector<AcmEntry> disabled;  ///< the pairs to disable, by link indices
  int checked_pairs = 0;           ///< pairs that stay enabled
  int samples = 0;
  std::uint64_t seed = 0;
  double time_s = 0;
};

/// Classifies every pair of links with collision geometry in `links` (from
/// make_robot_bodies(model, {})) with the exact FCL checker on `settings.samples` uniform
/// random configurations (seeded: the same seed gives the same result).
AcmResult generate_acm(const robot::RobotModel& model, const RobotBodies& links,
                       const AcmSettings& settings = {});

/// The result as an SRDF document with one `<disable_collisions link1 link2 reason>` line
/// per pair, and a comment naming samples and seed.
std::string acm_to_srdf(const robot::RobotModel& model, const AcmResult& result);

}  // namespace pickplan::collision
