#pragma once
// The one quaternion form every output writes: unit length, w >= 0 (q and -q are the same
// rotation; the sign is fixed so equal rotations print equal).
#include <Eigen/Geometry>

namespace pickplan::geometry {

inline Eigen::Quaterniond output_quaternion(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return q;
}

}  // namespace pickplan::geometry
