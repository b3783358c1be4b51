// The grasp database: what `pickplan grasps list|show` read, from Python.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <map>
#include <optional>

#include "bindings.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::python {
namespace {

class Database {
 public:
  Database(const std::string& path, const std::string& mode)
      : db_(db::GraspDatabase::open(path, open_mode(mode))) {}

  py::list objects() const {
    py::list out;
    for (const auto& o : db_.objects()) {
      py::dict d;
      d["id"] = o.id;
      d["name"] = o.name;
      d["hash"] = o.hash;
      d["source_path"] = o.source_path;
      d["unit"] = o.unit;
      d["triangles"] = o.triangles;
      d["volume_m3"] = o.has_mass_properties ? py::object(py::float_(o.volume)) : py::object(py::none());
      d["mass_kg"] = o.has_mass_properties ? py::object(py::float_(o.mass)) : py::object(py::none());
      out.append(d);
    }
    return out;
  }

  py::list runs() const {
    py::list out;
    for (const auto& r : db_.runs()) {
      py::dict d;
      d["id"] = r.id;
      d["object"] = r.object_name;
      d["hand"] = r.hand_name;
      d["planner"] = r.planner;
      d["settings"] = r.settings_json;
      d["seed"] = r.seed;
      d["status"] = r.status;
      d["started_at"] = r.started_at;
      d["finished_at"] = r.finished_at;
      d["attempts"] = r.attempts;
      d["candidates"] = r.summary.candidates;
      d["force_closure"] = r.summary.force_closure;
      d["distinct_fc"] = r.summary.distinct_fc;
      d["time_s"] = r.summary.time_s;
      d["grasps"] = r.grasp_count;
      out.append(d);
    }
    return out;
  }

  py::list grasps(const std::string& object, const std::string& hand, const std::string& planner,
                  std::int64_t run, bool fc_only, std::int64_t limit) {
    db::GraspQuery q;
    q.object = object;
    q.hand = hand;
    q.planner = planner;
    q.run_id = run;
    q.force_closure_only = fc_only;
    q.limit = limit;
    py::list out;
    for (const auto& s : db_.query_grasps(q)) out.append(stored(s));
    return out;
  }

  py::dict grasp(std::int64_t id) {
    const auto s = db_.get_grasp(id);
    if (!s) throw py::key_error("grasp " + std::to_string(id) + ": not in " + db_.path().string());
    return stored(*s);
  }

  std::int64_t count() const { return db_.count_grasps(); }
  std::string integrity_check() const { return db_.integrity_check(); }

 private:
  static db::OpenMode open_mode(const std::string& m) {
    if (m == "read") return db::OpenMode::kReadOnly;
    if (m == "write") return db::OpenMode::kReadWrite;
    if (m == "create") return db::OpenMode::kCreate;
    throw py::value_error("mode '" + m + "': use 'read', 'write' or 'create'");
  }

  py::dict stored(const db::StoredGrasp& s) {
    py::dict d = grasp_dict(s.grasp, links(s.hand_id));
    d["run"] = s.run_id;
    d["object"] = s.object_name;
    d["object_hash"] = s.object_hash;
    d["joint_names"] = s.joint_names;
    return d;
  }

  /// The stored hand's link names (its file reloaded once); empty when it cannot be.
  const std::vector<std::string>& links(std::int64_t hand_id) {
    auto [it, fresh] = links_.try_emplace(hand_id);
    if (fresh) {
      if (const auto rec = db_.hand(hand_id)) {
        try {
          for (const auto& l : hand::load_hand(rec->file_path).kinematics.links)
            it->second.push_back(l.name);
        } catch (const Error&) {
        }
      }
    }
    return it->second;
  }

  db::GraspDatabase db_;
  std::map<std::int64_t, std::vector<std::string>> links_;
};

}  // namespace

void add_database(py::module_& m) {
  py::class_<Database>(m, "GraspDatabase", "The grasp database (SQLite), docs/database.md.")
      .def(py::init<const std::string&, const std::string&>(), py::arg("path"),
           py::arg("mode") = "read",
           "Opens a grasp database: mode 'read' (the file must exist; nothing written), 'write', "
           "or 'create' (a missing file becomes a new database). Raises InputError for a file "
           "that is not a pickplan database, damaged, or missing.\n\n"
           ">>> db = pickplan.GraspDatabase('grasps.db')")
      .def("objects", &Database::objects, "stored objects: id, name, hash, ...")
      .def("runs", &Database::runs, "planner runs: id, object, hand, planner, status, counts")
      .def("grasps", &Database::grasps, py::arg("object") = "", py::arg("hand") = "",
           py::arg("planner") = "", py::arg("run") = -1, py::arg("fc_only") = false,
           py::arg("limit") = -1,
           "`pickplan grasps list` as a list of grasp dicts (object: name, hash or a hash "
           "prefix of >= 6 hex digits; empty and -1 match everything)")
      .def("grasp", &Database::grasp, py::arg("id"), "`pickplan grasps show ID`; KeyError if absent")
      .def("count_grasps", &Database::count)
      .def("integrity_check", &Database::integrity_check, "SQLite's integrity_check: 'ok' when sound");
}

}  // namespace pickplan::python
