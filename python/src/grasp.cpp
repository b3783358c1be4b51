// Hands and grasp evaluation: the shipped hands, a hand file, closing a hand at a pose on an
// object and scoring it as `pickplan grasp eval` does.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "bindings.hpp"
#include "pickplan/db/build.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/db/plan_run.hpp"
#include "pickplan/geometry/mesh_bvh.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::python {
namespace {

/// What the planners see of an object (BVH, ray caster, validation), built once.
struct GraspObject {
  std::shared_ptr<const grasp::ObjectContext> ctx;
};

GraspObject make_object(const geometry::TriangleMesh& mesh) {
  py::gil_scoped_release free;
  return {std::make_shared<const grasp::ObjectContext>(mesh)};
}

py::object parse_json(const std::string& text) {
  return py::module_::import("json").attr("loads")(text.empty() ? std::string("{}") : text);
}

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

std::vector<std::string> link_names(const hand::HandModel& h);

/// Where plan_grasps stores its run (db: a database file, as `grasps plan --db`).
struct StoreIn {
  std::optional<std::string> db;
  std::string object_name, source_path, unit;
};

/// The run planned before, as `grasps plan --db --json` reports a finished run, with its
/// stored grasps.
py::dict finished_run(const db::PlannerRun& run, const Hand& hand, const std::string& db_path) {
  py::dict d;
  d["hand"] = hand.h->name;
  d["planner"] = run.planner;
  d["seed"] = run.seed;
  d["db"] = db::display_name(db_path);
  d["run_id"] = run.id;
  d["run_state"] = "finished";
  d["status"] = run.status;
  d["candidates"] = run.summary.candidates;
  d["force_closure"] = run.summary.force_closure;
  d["fc_ratio"] = run.summary.candidates > 0 ? static_cast<double>(run.summary.force_closure) /
                                                   static_cast<double>(run.summary.candidates)
                                             : 0.0;
  d["distinct_fc"] = run.summary.distinct_fc;
  d["time_s"] = number_or_none(run.summary.time_s);
  const py::list grasps = stored_grasps(db_path, run.id);
  py::list ids;
  for (const auto& g : grasps) ids.append(g["id"]);
  d["grasp_ids"] = ids;
  d["grasps"] = grasps;
  return d;
}

py::dict plan(const py::object& object, const Hand& hand, const std::string& planner, int n,
              double budget_s, std::uint64_t seed, const std::optional<std::string>& preshape,
              long max_candidates, const py::object& settings, const StoreIn& store) {
  if (n < 1) throw py::value_error("n: must be at least 1 (grasps to find)");
  if (!(budget_s > 0)) throw py::value_error("budget_s: must be a positive number of seconds");
  if (max_candidates < 1) throw py::value_error("max_candidates: must be at least 1");
  GraspObject obj = py::isinstance<GraspObject>(object)
                        ? object.cast<GraspObject>()
                        : make_object(object.cast<const geometry::TriangleMesh&>());
  auto gen = grasp::make_generator(planner, generator_settings(settings));
  grasp::PlanSettings s;
  s.n = n;
  s.budget_s = budget_s;
  s.seed = seed;
  s.max_candidates = max_candidates;
  s.preshape = preshape.value_or("");
  grasp::PlanResult r;
  std::int64_t run_id = -1;
  db::RunState state = db::RunState::kNew;
  if (store.db) {
    // As `grasps plan --db`: the run and each grasp as it is found committed to the file; an
    // identical finished run is not planned again.
    if (store.unit != "m" && store.unit != "cm" && store.unit != "mm" && store.unit != "in")
      throw py::value_error("unit: '" + store.unit + "': give the unit the mesh was read in: m, cm, mm or in");
    if (store.object_name.empty()) throw py::value_error("object_name: give the object's name");
    const std::string run_settings =
        db::plan_run_settings(n, budget_s, s.preshape, gen->settings_json());
    std::optional<db::PlannerRun> finished;
    {
      py::gil_scoped_release free;
      auto database = db::GraspDatabase::open(*store.db, db::OpenMode::kCreate);
      const auto begun = db::begin_plan_run(
          database,
          db::make_object_record(obj.ctx->mesh, store.object_name, store.source_path, store.unit),
          *hand.h, planner, run_settings, seed);
      run_id = begun.run.id;
      state = begun.state;
      if (state == db::RunState::kFinished) {
        finished = begun.run;
      } else {
        r = db::plan_into_run(database, run_id, run_settings, *gen, *obj.ctx, *hand.h, s);
      }
    }
    if (finished) return finished_run(*finished, hand, *store.db);
  } else {
    py::gil_scoped_release free;
    r = grasp::plan_grasps(*gen, *obj.ctx, *hand.h, s);
  }
  py::dict d;
  d["hand"] = hand.h->name;
  d["planner"] = r.planner;
  d["seed"] = r.seed;
  d["n"] = n;
  d["budget_s"] = budget_s;
  d["status"] = std::string(to_string(r.status));
  d["candidates"] = r.candidates;
  d["collision_rejected"] = r.collision_rejected;
  d["missed"] = r.missed;
  d["force_closure"] = r.force_closure;
  d["fc_ratio"] = r.fc_ratio;
  d["distinct_fc"] = r.distinct_fc;
  d["time_s"] = r.time_s;
  d["prepare_s"] = r.prepare_s;
  d["settings"] = parse_json(r.settings_json);
  d["stats"] = parse_json(r.stats_json);
  py::list grasps;
  const auto links = link_names(*hand.h);
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    py::dict gd = grasp_dict(r.grasps[i], links);
    gd["index"] = i;
    grasps.append(gd);
  }
  d["grasps"] = grasps;
  if (store.db) {
    d["db"] = db::display_name(*store.db);
    d["run_id"] = run_id;
    d["run_state"] = db::to_string(state);
  }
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

  py::class_<GraspObject>(m, "GraspObject",
                          "An object prepared for grasp planning (BVH, ray caster, validation): "
                          "build once, plan many times.")
      .def(py::init(&make_object), py::arg("mesh"))
      .def_property_readonly("solid", [](const GraspObject& o) { return o.ctx->solid; })
      .def_property_readonly("build_s", [](const GraspObject& o) { return o.ctx->build_s; });

  m.def("planner_names", &grasp::generator_names,
        "Names of the grasp planners (`pickplan grasps plan --planner`).");
  m.def(
      "plan_grasps",
      [](const py::object& object, const Hand& hand, const std::string& planner, int n,
         double budget_s, std::uint64_t seed, const std::optional<std::string>& preshape,
         long max_candidates, const py::object& settings, const std::optional<std::string>& db,
         const std::string& object_name, const std::string& source_path, const std::string& unit) {
        return plan(object, hand, planner, n, budget_s, seed, preshape, max_candidates, settings,
                    {db, object_name, source_path, unit});
      },
      py::arg("object"), py::arg("hand"), py::arg("planner"), py::arg("n") = 100,
      py::arg("budget_s") = 10.0, py::arg("seed") = 0, py::arg("preshape") = py::none(),
      py::arg("max_candidates") = 1000000, py::arg("settings") = py::none(),
      py::arg("db") = py::none(), py::arg("object_name") = "object", py::arg("source_path") = "",
      py::arg("unit") = "m",
      "`pickplan grasps plan`: candidates from `planner` on `object` (a Mesh or a "
      "GraspObject) with `settings` (the planner's settings object, e.g. "
      "pickplan.MedialGridSettings(); None: its defaults), the hand closed and scored on each, "
      "until n distinct force-closure grasps or the budget ends (GIL released). A dict with the "
      "CLI's JSON keys: status (ok, timeout, no_result), candidates, collision_rejected, missed, "
      "force_closure, fc_ratio, distinct_fc, time_s, prepare_s, settings, stats, grasps (ranked, "
      "best first). Same seed, same grasps.\n\n"
      "With db (a grasp database file, created if missing), as `grasps plan --db`: the object "
      "(recorded as object_name, source_path, read in unit), the hand and the run are stored and "
      "each grasp committed as it is found; adds db, run_id and run_state (new, resumed). An "
      "identical finished run is not planned again: run_state 'finished', its stored summary, "
      "grasp_ids and grasps (as GraspDatabase.grasps).\n\n"
      ">>> r = pickplan.plan_grasps(bracket, pickplan.Hand('franka_hand'), 'medial-grid', n=50)");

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
