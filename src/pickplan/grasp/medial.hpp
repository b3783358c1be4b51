#pragma once
// The medial planners' view of the medial axis: the inscribed balls (geometry/medial_axis.hpp,
// shrinking-ball method) and the local classification medial-grid uses.
#include <cstdint>

#include "pickplan/geometry/medial_axis.hpp"

namespace pickplan::grasp {

using geometry::compute_medial_balls;
using geometry::MedialBall;
using geometry::MedialBalls;
using geometry::MedialBallSettings;
using geometry::Vec3;

/// Local shape of the medial axis around one ball (medial-grid's classification).
enum class MedialClass : std::uint8_t {
  kPoint,        ///< neighbouring centres collapse to a point (sphere-like part)
  kAxis,         ///< centres along a line: a symmetry axis (tube, handle, bar)
  kPlaneRim,     ///< centres on a sheet, ball at its boundary (rim of a plate or box)
  kPlaneInside,  ///< centres on a sheet, ball inside it
};
const char* to_string(MedialClass c);

}  // namespace pickplan::grasp
