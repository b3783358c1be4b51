// Argument checks the bindings share.
#include <Eigen/Geometry>

#include "bindings.hpp"

namespace pickplan::python {

py::array_t<double, py::array::c_style> as_matrix(const py::handle& a, py::ssize_t cols,
                                                  const char* arg) {
  py::array_t<double, py::array::c_style | py::array::forcecast> out;
  try {
    out = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  } catch (const py::error_already_set&) {
  }
  if (!out) throw py::value_error(std::string(arg) + ": expected an array of numbers");
  if (cols > 0 && (out.ndim() != 2 || out.shape(1) != cols))
    throw py::value_error(std::string(arg) + ": expected shape (n, " + std::to_string(cols) +
                          "), got " + std::to_string(out.ndim()) + " dimensions" +
                          (out.ndim() == 2 ? " with " + std::to_string(out.shape(1)) + " columns"
                                           : std::string()));
  return out;
}

Eigen::Isometry3d rigid_pose(const Eigen::Matrix4d& m, const char* arg) {
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      R.determinant() < 0 || (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12)
    throw py::value_error(std::string(arg) + ": expected a 4 x 4 rigid transform (rotation, "
                          "translation, last row 0 0 0 1)");
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = R;
  p.translation() = m.topRightCorner<3, 1>();
  return p;
}

}  // namespace pickplan::python
