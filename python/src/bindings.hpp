#pragma once
// Internal to the Python module: each area's registration, and the array checks they share.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>

#include <any>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pickplan/grasp/grasp.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/motion/planning_robot.hpp"

namespace pickplan::python {

namespace py = pybind11;

/// A C-contiguous float64 array of `cols` columns (rows, cols) or, with `cols` 0, any shape;
/// ValueError naming `arg` for another shape or a dtype that does not convert to float64.
py::array_t<double, py::array::c_style> as_matrix(const py::handle& a, py::ssize_t cols,
                                                  const char* arg);

/// pickplan.Robot: the robot as the planners load it (URDF, SRDF, collision bodies, spheres).
struct Robot {
  std::shared_ptr<const motion::PlanningRobot> r;
  const robot::RobotModel& model() const { return r->model; }
};
/// q from a 1-D array of the robot's dof values; ValueError otherwise.
std::vector<double> configuration(const Robot& rb, const py::handle& q);

/// pickplan.Hand: a loaded hand, shared by whatever uses it.
struct Hand {
  std::shared_ptr<const hand::HandModel> h;
};

/// A 4 × 4 rigid transform as a pose; ValueError naming `arg` for anything else.
Eigen::Isometry3d rigid_pose(const Eigen::Matrix4d& m, const char* arg);

/// plan_motion's `path_constraints` (None or a list of at most one dict: link, orientation,
/// tolerance, frame) as the planners take it; ValueError/TypeError naming the field.
std::optional<motion::OrientationConstraint> path_constraint(const robot::RobotModel& model,
                                                             const py::handle& items);

/// A grasp as `pickplan grasps plan --json` prints one (pose as a 4 × 4 matrix; contact
/// links by name from `links`, the hand's link names, None when unknown).
py::dict grasp_dict(const grasp::Grasp& g, const std::vector<std::string>& links);
/// A number, or None for NaN (not computed).
py::object number_or_none(double x);

/// The grasps of run `run_id` in the database file `db_path`, as GraspDatabase.grasps.
py::list stored_grasps(const std::string& db_path, std::int64_t run_id);

void add_mesh(py::module_& m);
void add_database(py::module_& m);
void add_sim(py::module_& m);
void add_motion(py::module_& m);
void add_pick(py::module_& m);
void add_settings(py::module_& m);
/// A generator settings object from Python as make_generator takes it (empty for None).
std::any generator_settings(const py::object& settings);
void add_grasp(py::module_& m);
void add_robot(py::module_& m);
/// pickplan.view_glb, pickplan.export_view (view.cpp).
void add_view(py::module_& m);

}  // namespace pickplan::python
