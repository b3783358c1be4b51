#pragma once
// Shared pieces of the grasp benchmarks.
#include <Eigen/Geometry>

#include "pickplan/core/rng.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::bench {

/// A TCP pose with a uniformly random orientation, within 30 % of the box's extent of its
/// centre (the grasp benchmarks' candidate poses).
inline hand::Pose random_pose_near(Rng& rng, const geometry::Aabb& box) {
  hand::Pose p = hand::Pose::Identity();
  p.linear() = Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal())
                   .normalized()
                   .toRotationMatrix();
  p.translation() = box.center() + 0.3 * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1),
                                                         rng.uniform(-1, 1))
                                             .cwiseProduct(box.extent());
  return p;
}

}  // namespace pickplan::bench
