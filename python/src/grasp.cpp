// Hands and grasp evaluation: the shipped hands, a hand file, closing a hand at a pose on an
// object and scoring it as `pickplan grasp eval` does.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "bindings.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::python {
namespace {

struct Hand {
  std::shared_ptr<const hand::HandModel> h;
};

std::vector<std::string> link_names(const hand::HandModel& h) {
  std::vector<std::string> n;
  for (const auto& l : h.kinematics.links) n.push_back(l.name);
  return n;
}

py::list contacts_list(const std::vector<hand::HandContact>& contacts,
                       const std::vector<std::string>& links) {
  py::list out;
  for (const auto& c : contacts) {
    py::dict d;
    d["point_m"] = Eigen::Vector3d(c.point);
    d["normal"] = Eigen::Vector3d(c.normal);
    d["link"] = c.link >= 0 && static_cast<std::size_t>(c.link) < links.size()
                    ? py::object(py::str(links[c.link]))
                    : py::object(py::none());
    d["finger"] = c.finger;
    d["model"] = c.soft ? "soft_finger" : "point";
    out.append(d);
  }
  return out;
}

py::dict evaluate(const geometry::TriangleMesh& mesh, const Hand& hand, const Eigen::Matrix4d& pose,
                  const std::optional<std::string>& preshape, bool approach, bool compute_volume,
                  std::optional<double> friction) {
  const auto& h = *hand.h;
  if (!mesh.all_finite()) throw py::value_error("mesh: has NaN/Inf vertices");
  grasp::GraspEvalSettings s;
  s.closing.preshape = preshape.value_or(h.default_preshape);
  s.approach = approach;
  s.compute_volume = compute_volume;
  if (friction) {
    if (!(*friction >= 0) || !std::isfinite(*friction))
      throw py::value_error("friction: give a finite number >= 0");
    s.friction = friction;
  }
  const hand::Pose tcp = rigid_pose(pose, "pose");
  grasp::GraspEvaluation e;
  {
    py::gil_scoped_release free;
    const geometry::MeshBvh bvh(mesh);
    const auto info = grasp::object_frame_info(mesh);
    quality::QualityWorkspace ws;
    e = grasp::evaluate_grasp(h, mesh, bvh, info, tcp, s, ws);
  }
  py::dict d;
  d["hand"] = h.name;
  d["preshape"] = s.closing.preshape;
  d["contacts"] = contacts_list(e.closing.contacts, link_names(h));
  d["force_closure"] = e.quality.force_closure;
  d["epsilon"] = e.quality.epsilon;
  d["volume"] = number_or_none(e.volume);
  d["collision"] = e.closing.collision;
  d["collision_link"] = e.closing.collision_link;
  d["fingers_touching"] =
      std::count(e.closing.finger_touched.begin(), e.closing.finger_touched.end(), true);
  d["finger_travel_m"] = e.closing.finger_travel;
  d["joint_values"] = e.closing.q;
  d["valid"] = e.valid;
  d["approach"] = approach;
  d["approach_travel_m"] = e.closing.approach_travel;
  d["retries"] = e.closing.retries;
  d["closing_time_s"] = e.closing.time_s;
  return d;
}

}  // namespace

py::object number_or_none(double x) {
  return std::isnan(x) ? py::object(py::none()) : py::object(py::float_(x));
}

py::dict grasp_dict(const grasp::Grasp& g, const std::vector<std::string>& links) {
  py::dict d;
  if (g.id >= 0) d["id"] = g.id;
  d["rank"] = g.rank;
  d["score"] = number_or_none(g.quality.score);
  d["hand"] = g.hand;
  d["planner"] = g.planner;
  d["seed"] = g.seed;
  d["grasp_type"] = g.grasp_type;
  d["pose"] = Eigen::Matrix4d(g.pose.matrix());
  d["start_point_m"] = Eigen::Vector3d(g.start_point);
  d["approach"] = Eigen::Vector3d(g.approach);
  d["roll_rad"] = g.roll;
  d["preshape"] = g.preshape;
  d["preshape_q"] = g.preshape_q;
  d["final_q"] = g.final_q;
  d["force_closure"] = g.quality.force_closure;
  d["epsilon"] = g.quality.epsilon;
  d["volume"] = number_or_none(g.quality.volume);
  d["norm"] = g.quality.norm;
  d["contacts"] = contacts_list(g.contacts, links);
  d["candidate_index"] = g.candidate_index;
  return d;
}

void add_grasp(py::module_& m) {
  m.def(
      "hand_names",
      [] {
        std::vector<std::string> n;
        for (const auto& [name, path] : hand::shipped_hands()) n.push_back(name);
        return n;
      },
      "Names of the shipped hands (`pickplan hand list`).");

  py::class_<Hand>(m, "Hand", "A hand: kinematics (URDF), TCP, closing joints, preshapes, contact model.")
      .def(py::init([](const std::string& name_or_path) {
             return Hand{std::make_shared<const hand::HandModel>(hand::load_hand_by_name(name_or_path))};
           }),
           py::arg("name"),
           "A shipped hand by name (pickplan.hand_names()) or a hand YAML path.\n\n"
           ">>> franka = pickplan.Hand('franka_hand')")
      .def_property_readonly("name", [](const Hand& h) { return h.h->name; })
      .def_property_readonly("dof", [](const Hand& h) { return h.h->dof(); })
      .def_property_readonly("max_aperture", [](const Hand& h) { return h.h->max_aperture; },
                             "m between the fingers fully open")
      .def_property_readonly("friction", [](const Hand& h) { return h.h->friction; })
      .def_property_readonly("material", [](const Hand& h) { return h.h->material; })
      .def_property_readonly("default_preshape", [](const Hand& h) { return h.h->default_preshape; })
      .def_property_readonly("preshapes", [](const Hand& h) { return h.h->preshapes; },
                             "{name: joint values}")
      .def_property_readonly("grasp_types", [](const Hand& h) { return h.h->grasp_types; })
      .def_property_readonly("tcp", [](const Hand& h) { return Eigen::Matrix4d(h.h->tcp.matrix()); },
                             "4 × 4 TCP in the palm link (z approach, y closing)")
      .def("__repr__", [](const Hand& h) { return "<pickplan.Hand " + h.h->name + ">"; });

  m.def("evaluate_grasp", &evaluate, py::arg("mesh"), py::arg("hand"), py::arg("pose"),
        py::arg("preshape") = py::none(), py::arg("approach") = false,
        py::arg("compute_volume") = true, py::arg("friction") = py::none(),
        "`pickplan grasp eval`: the hand opened to `preshape` (default: the hand's) with its TCP "
        "at `pose` (4 × 4, object frame), closed to contact and scored. With approach=True the "
        "pose is where the approach starts. A dict with the CLI's JSON keys: contacts "
        "(point_m, normal, link, finger, model), force_closure, epsilon, volume (None when not "
        "computed), collision, collision_link, fingers_touching, finger_travel_m, "
        "joint_values, valid, approach_travel_m, retries, closing_time_s.\n\n"
        ">>> pose = np.eye(4); pose[:3, :3] = np.diag([1, -1, -1]); pose[:3, 3] = [0.002, 0.015, 0]\n"
        ">>> pickplan.evaluate_grasp(bracket, pickplan.Hand('franka_hand'), pose)['epsilon']");
}

}  // namespace pickplan::python
