// plan_motion's `path_constraints`: MoveIt's path_constraints.orientation_constraints as a
// list of one dict, read into motion::OrientationConstraint with the checks `pickplan plan`
// makes of the request YAML.
#include <Eigen/Geometry>

#include "bindings.hpp"

namespace pickplan::python {
namespace {

constexpr const char* kFields = "link, orientation, tolerance, frame";

/// `orientation`: a quaternion [x, y, z, w] (normalized), a 3 × 3 rotation or a 4 × 4 rigid
/// transform (its rotation).
Eigen::Matrix3d orientation(const py::handle& v, const std::string& where) {
  const auto a = as_matrix(v, 0, where.c_str());
  const auto bad = [&](const std::string& why) { return py::value_error(where + ": " + why); };
  if (a.ndim() == 1 && a.shape(0) == 4) {
    const Eigen::Quaterniond q(a.at(3), a.at(0), a.at(1), a.at(2));
    if (!q.coeffs().allFinite()) throw bad("a quaternion [x, y, z, w] of finite numbers");
    if (!(q.norm() > 1e-9)) throw bad("zero quaternion; use [0, 0, 0, 1] for none");
    return q.normalized().toRotationMatrix();
  }
  if (a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4)
    return rigid_pose(Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(a.data()),
                      where.c_str())
        .linear();
  if (a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) == 3) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(a.data());
    try {
      return rigid_pose(m, where.c_str()).linear();
    } catch (const py::value_error&) {
      throw bad("expected a 3 x 3 rotation matrix (orthonormal, determinant 1)");
    }
  }
  throw bad("expected a quaternion [x, y, z, w], a 3 x 3 rotation or a 4 x 4 pose");
}

/// `tolerance`: [rx, ry, rz], rad, each finite and >= 0.
robot::Vec3 tolerance(const py::handle& v, const std::string& where) {
  const auto a = as_matrix(v, 0, where.c_str());
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(where + ": expected [rx, ry, rz] (rad about the target frame's axes)");
  const robot::Vec3 t(a.at(0), a.at(1), a.at(2));
  if (!t.allFinite() || t.minCoeff() < 0)
    throw py::value_error(where + ": a tolerance is >= 0 (rad)");
  return t;
}

int link(const robot::RobotModel& model, const py::dict& d, const std::string& f) {
  if (!d.contains("link"))
    throw py::value_error(f + ".link: missing (the link whose orientation is held)");
  if (!py::isinstance<py::str>(d["link"])) throw py::type_error(f + ".link: expected a link name");
  const auto name = d["link"].cast<std::string>();
  const int l = model.find_link(name);
  if (l < 0)
    throw py::value_error(f + ".link: '" + name + "' is not a link of robot '" + model.name + "'");
  return l;
}

void check_frame(const robot::RobotModel& model, const py::dict& d, const std::string& f) {
  if (!d.contains("frame") || d["frame"].is_none()) return;
  if (!py::isinstance<py::str>(d["frame"]))
    throw py::type_error(f + ".frame: expected a frame name (the robot's root link)");
  const auto frame = d["frame"].cast<std::string>();
  const std::string& root = model.links[model.root_link].name;
  if (!frame.empty() && frame != root)
    throw py::value_error(f + ".frame: '" + frame + "': give the orientation in the robot's root "
                          "frame '" + root + "'");
}

}  // namespace

std::optional<motion::OrientationConstraint> path_constraint(const robot::RobotModel& model,
                                                             const py::handle& items) {
  constexpr const char* arg = "path_constraints";
  if (items.is_none()) return std::nullopt;
  if (py::isinstance<py::str>(items) || py::isinstance<py::dict>(items) ||
      !py::isinstance<py::sequence>(items))
    throw py::type_error(std::string(arg) + ": expected a list of one constraint dict (" + kFields +
                         ")");
  const auto list = py::reinterpret_borrow<py::sequence>(items);
  if (list.size() == 0) return std::nullopt;
  if (list.size() > 1)
    throw py::value_error(std::string(arg) + ": expected a list of one constraint, got " +
                          std::to_string(list.size()));
  const std::string f = std::string(arg) + "[0]";
  if (!py::isinstance<py::dict>(list[0]))
    throw py::type_error(f + ": expected a dict (" + kFields + ")");
  const auto d = list[0].cast<py::dict>();
  for (const auto& [key, value] : d) {
    const auto k = py::str(key).cast<std::string>();
    if (k != "link" && k != "orientation" && k != "tolerance" && k != "frame")
      throw py::value_error(f + "." + k + ": not a field of a path constraint (" + kFields + ")");
  }
  motion::OrientationConstraint c;
  c.link = link(model, d, f);
  check_frame(model, d, f);
  if (d.contains("orientation")) c.target.linear() = orientation(d["orientation"], f + ".orientation");
  if (d.contains("tolerance")) c.tolerance = tolerance(d["tolerance"], f + ".tolerance");
  return c;
}

}  // namespace pickplan::python
