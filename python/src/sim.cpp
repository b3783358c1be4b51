// Physics verification from Python: `pickplan sim grasp` (MuJoCo) with the simulator built once
// per hand and object.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "bindings.hpp"
#include "pickplan/sim/grasp_sim.hpp"

namespace pickplan::python {
namespace {

class Simulator {
 public:
  Simulator(const geometry::TriangleMesh& mesh, const Hand& hand, double mass, double density,
            double budget_s)
      : hand_(hand.h) {
    if (!(budget_s > 0)) throw py::value_error("budget_s: must be a positive number of seconds");
    if (mass < 0) throw py::value_error("mass: give kg > 0, or 0 for density × volume");
    sim::SimObject obj;
    obj.mesh = mesh;
    obj.mass = mass;
    obj.density = density;
    sim::SimSettings s;
    s.budget_s = budget_s;
    py::gil_scoped_release free;
    sim_ = std::make_unique<sim::GraspSimulator>(*hand_, obj, std::vector<sim::Fixture>{}, s);
  }

  py::dict simulate(const Eigen::Matrix4d& pose, const std::optional<std::vector<double>>& preshape_q,
                    const std::optional<std::string>& preshape) {
    if (preshape_q && preshape)
      throw py::value_error("give preshape (a name) or preshape_q (joint values), not both");
    const auto tcp = rigid_pose(pose, "pose");
    const std::vector<double> q =
        preshape_q ? *preshape_q : hand_->preshape(preshape.value_or(hand_->default_preshape));
    sim::GraspSimResult r;
    {
      py::gil_scoped_release free;
      r = sim_->simulate(tcp, q);
    }
    py::dict d;
    d["holds"] = r.holds;
    d["failed_phase"] = r.failed_phase;
    d["reason"] = r.reason;
    d["fingers_gripping"] = r.fingers_gripping;
    d["fingers_at_end"] = r.fingers_at_end;
    d["max_translation_m"] = r.max_translation;
    d["max_rotation_rad"] = r.max_rotation;
    d["closed_q"] = r.closed_q;
    d["sim_time_s"] = r.sim_time_s;
    d["steps"] = r.steps;
    d["max_contacts"] = r.max_contacts;
    d["max_constraints"] = r.max_constraints;
    d["time_s"] = r.time_s;
    d["timed_out"] = r.timed_out;
    return d;
  }

  double mass() const { return sim_->object_mass(); }
  py::dict decomposition() const {
    const auto& c = sim_->decomposition();
    py::dict d;
    d["pieces"] = c.pieces.size();
    d["volume_error"] = c.volume_error;
    return d;
  }
  const std::string& mjcf() const { return sim_->mjcf(); }

 private:
  std::shared_ptr<const hand::HandModel> hand_;
  std::unique_ptr<sim::GraspSimulator> sim_;
};

}  // namespace

void add_sim(py::module_& m) {
  py::class_<Simulator>(m, "GraspSimulator",
                        "`pickplan sim grasp`: a hand and an object compiled into a MuJoCo model "
                        "once; each simulate() closes the hand with its rated force, lifts and "
                        "shakes the object free-floating (docs/simulation.md).")
      .def(py::init<const geometry::TriangleMesh&, const Hand&, double, double, double>(),
           py::arg("mesh"), py::arg("hand"), py::arg("mass") = 0.0, py::arg("density") = 1000.0,
           py::arg("budget_s") = 10.0,
           "mesh: the object (closed); hand: a Hand; mass in kg (0: density × volume); budget_s "
           "per simulate() call.")
      .def("simulate", &Simulator::simulate, py::arg("pose"), py::arg("preshape_q") = py::none(),
           py::arg("preshape") = py::none(),
           "The hand's TCP at `pose` (4 × 4, object frame) opened to `preshape` (a name; "
           "default the hand's) or `preshape_q`: a dict with `pickplan sim grasp --json`'s result "
           "keys (holds, failed_phase, reason, fingers_gripping, max_translation_m, ...).\\n\\n"
           ">>> sim = pickplan.GraspSimulator(bracket, franka, mass=0.02)\\n"
           ">>> sim.simulate(plan['grasps'][0]['pose'], plan['grasps'][0]['preshape_q'])['holds']")
      .def_property_readonly("mass_kg", &Simulator::mass)
      .def_property_readonly("decomposition", &Simulator::decomposition,
                             "the object's convex decomposition: pieces, volume_error")
      .def_property_readonly("mjcf", &Simulator::mjcf, "the generated MuJoCo model text");
}

}  // namespace pickplan::python
