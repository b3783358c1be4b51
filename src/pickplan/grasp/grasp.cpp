#include "pickplan/grasp/grasp.hpp"

#include <Eigen/Geometry>

namespace pickplan::grasp {

PoseDistance pose_distance(const Pose& a, const Pose& b) {
  PoseDistance d;
  d.translation = (a.translation() - b.translation()).norm();
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  d.rotation = qa.angularDistance(qb);
  return d;
}

bool distinct(const Pose& a, const Pose& b, const DistinctSettings& s) {
  const auto d = pose_distance(a, b);
  return d.translation >= s.min_translation || d.rotation >= s.min_rotation;
}

}  // namespace pickplan::grasp
