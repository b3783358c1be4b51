// The grasp database: what `pickplan grasps list|show` read, from Python.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <map>
#include <optional>
#include <type_traits>

#include "bindings.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/db/acronym.hpp"
#include "pickplan/db/build.hpp"
#include "pickplan/db/export.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/db/stored_hands.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::python {
namespace {

class Database {
 public:
  Database(const std::string& path, const std::string& mode)
      : db_(db::GraspDatabase::open(path, open_mode(mode))), hands_(db_) {}
  Database(Database&&) = delete;  // hands_ refers to db_

  const db::GraspDatabase& database() const { return db_; }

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

  /// The stored hand's link names (db::StoredHands: its file, else the shipped hand of that
  /// name); empty when it cannot be loaded.
  const std::vector<std::string>& links(std::int64_t hand_id) { return hands_.link_names(hand_id); }

  db::GraspDatabase db_;
  db::StoredHands hands_;
};

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

py::dict build_database(const std::string& manifest, const Hand& hand, const std::string& planner,
                        const std::string& db_path, int n, long max_candidates,
                        std::uint64_t seed, const std::string& preshape,
                        const std::string& shard, double object_budget_s, double budget_s,
                        bool retry_incomplete) {
  db::BuildSettings s;
  s.planner = planner;
  s.n = n;
  s.max_candidates = max_candidates;
  s.seed = seed;
  s.preshape = preshape;
  s.shard = db::parse_shard(shard, "shard");
  s.object_budget_s = object_budget_s;
  if (!(budget_s > 0)) throw InputError("budget_s: must be a positive number of seconds");
  s.deadline = Deadline(budget_s);
  s.retry_incomplete = retry_incomplete;
  std::string text;
  {
    py::gil_scoped_release free;
    const auto entries = db::read_manifest(manifest);
    (void)grasp::make_generator(planner);
    auto database = db::GraspDatabase::open(db_path, db::OpenMode::kCreate);
    const auto r = db::build_database(database, entries, *hand.h, s);
    text = db::to_json(r);
  }
  py::dict out = json_loads(text);
  out["shard"] = std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  out["db"] = db::display_name(db_path);
  return out;
}

py::dict merge_databases(const std::vector<std::string>& inputs, const std::string& out_path) {
  std::string text;
  {
    py::gil_scoped_release free;
    const std::vector<std::filesystem::path> paths(inputs.begin(), inputs.end());
    text = db::to_json(db::merge_database_files(paths, out_path).total);
  }
  py::dict out = json_loads(text);
  out["out"] = out_path;
  return out;
}

py::dict read_acronym(const std::string& path) {
  db::AcronymFile f;
  {
    py::gil_scoped_release free;
    f = db::read_acronym(path);
  }
  const auto stack = [](const std::vector<Eigen::Matrix4d>& ms) {
    py::array_t<double> a({static_cast<py::ssize_t>(ms.size()), py::ssize_t{4}, py::ssize_t{4}});
    auto v = a.mutable_unchecked<3>();
    for (std::size_t i = 0; i < ms.size(); ++i) {
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) v(static_cast<py::ssize_t>(i), r, c) = ms[i](r, c);
      }
    }
    return a;
  };
  py::dict d;
  d["object_file"] = f.object_file;
  d["object_scale"] = f.object_scale;
  d["object_mass"] = number_or_none(f.object_mass);
  d["object_hash"] = f.object_hash;
  d["gripper"] = f.gripper;
  d["transforms"] = stack(f.transforms);
  d["tcp_transforms"] = f.tcp_transforms.empty() ? py::object(py::none()) : py::object(stack(f.tcp_transforms));
  d["epsilon"] = f.epsilon.empty() ? py::object(py::none()) : py::object(py::array_t<double>(static_cast<py::ssize_t>(f.epsilon.size()), f.epsilon.data()));
  d["ids"] = f.ids.empty() ? py::object(py::none()) : py::object(py::array_t<std::int64_t>(static_cast<py::ssize_t>(f.ids.size()), f.ids.data()));
  return d;
}

/// export_grasps' settings as named arguments.
struct ExportArgs {
  std::string format;
  std::optional<std::string> out;
  std::string object, hand, planner;
  std::int64_t run;
  bool fc_only;
  std::int64_t limit;
  std::string object_name;
  double approach_distance, min_distance, max_contact_force;
  std::string graspit_robot;

  db::ExportSettings settings(std::vector<std::string>& warnings) const {
    if (out && out->empty()) throw py::value_error("out: give a path, or None");
    db::ExportSettings s;
    s.format = format;
    s.out = out.value_or("");
    s.query.object = object;
    s.query.hand = hand;
    s.query.planner = planner;
    s.query.run_id = run;
    s.query.force_closure_only = fc_only;
    s.query.limit = limit;
    s.object_name = object_name;
    s.approach_distance = approach_distance;
    s.min_distance = min_distance;
    s.max_contact_force = max_contact_force;
    s.graspit_robot = graspit_robot;
    s.names = db::SettingNames::kPython;
    s.warn = [&warnings](const std::string& w) { warnings.push_back(w); };
    return s;
  }
};

/// The export of an open database, or of the file `path` (checked before it is opened, as
/// `pickplan grasps export` does).
py::dict export_grasps(const Database* open, const std::string& path, const ExportArgs& a) {
  std::vector<std::string> warnings;
  const auto s = a.settings(warnings);
  db::ExportResult r;
  {
    py::gil_scoped_release free;
    if (open != nullptr) {
      r = db::export_grasps(open->database(), s);
    } else {
      db::check_export_settings(s, path);
      r = db::export_grasps(db::GraspDatabase::open(path, db::OpenMode::kReadOnly), s);
    }
  }
  py::dict d;
  d["count"] = r.count;
  d["format"] = s.format;
  d["out"] = a.out ? py::object(py::str(*a.out)) : py::object(py::none());
  d["text"] = s.format == "json" && r.count > 0 ? py::object(py::str(r.text)) : py::object(py::none());
  py::list files;
  for (const auto& f : r.files) files.append(f.string());
  d["files"] = files;
  d["warnings"] = warnings;
  return d;
}

/// export_grasps with its settings as named arguments; `db` an open Database or a file path.
template <typename Db>
py::dict export_named(const Db& db, const std::string& format,
                      const std::optional<std::string>& out, const std::string& object,
                      const std::string& hand, const std::string& planner, std::int64_t run,
                      bool fc_only, std::int64_t limit, const std::string& object_name,
                      double approach_distance, double min_distance, double max_contact_force,
                      const std::string& graspit_robot) {
  const ExportArgs a{format,      out,         object,        hand,
                     planner,     run,         fc_only,       limit,
                     object_name, approach_distance, min_distance, max_contact_force,
                     graspit_robot};
  if constexpr (std::is_same_v<Db, Database>) {
    return export_grasps(&db, "", a);
  } else {
    return export_grasps(nullptr, db, a);
  }
}

template <typename Db>
void def_export(py::module_& m, const char* doc) {
  m.def("export_grasps", &export_named<Db>, py::arg("db"), py::kw_only(),
        py::arg("format") = "json", py::arg("out") = py::none(), py::arg("object") = "",
        py::arg("hand") = "", py::arg("planner") = "", py::arg("run") = -1,
        py::arg("fc_only") = false, py::arg("limit") = -1, py::arg("object_name") = "",
        py::arg("approach_distance") = 0.10, py::arg("min_distance") = 0.05,
        py::arg("max_contact_force") = 0.0, py::arg("graspit_robot") = "", doc);
}

void add_export(py::module_& m) {
  const char* doc =
      "`pickplan grasps export`: the grasps of `db` (a GraspDatabase, or a database file opened "
      "read-only) that object, hand, planner, run, fc_only and limit select (as "
      "GraspDatabase.grasps), written in `format`: 'json' (moveit_msgs/Grasp-shaped, to `out` "
      "when given), 'acronym' (ACRONYM HDF5 file `out`; one object and one hand) or 'graspit' "
      "(one GraspIt! world file per grasp in the folder `out`). The same bytes as the CLI. "
      "Returns {count, format, out, text (json: the document, as the CLI prints it), files "
      "(written), warnings}; count 0 when none match (nothing written).\n\n"
      ">>> pickplan.export_grasps(pickplan.GraspDatabase('g.db'), format='acronym', "
      "out='g.h5', object='bracket')";
  def_export<Database>(m, doc);
  def_export<std::string>(m, doc);
}

}  // namespace

py::list stored_grasps(const std::string& db_path, std::int64_t run_id) {
  Database d(db_path, "read");
  return d.grasps("", "", "", run_id, false, -1);
}

void add_database(py::module_& m) {
  m.def("read_acronym", &read_acronym, py::arg("path"),
        "An ACRONYM-style HDF5 grasp file (`pickplan grasps export --format acronym`, or "
        "ACRONYM's own): object_file, object_scale, object_mass, object_hash, gripper, "
        "transforms (N, 4, 4) gripper frames, tcp_transforms, epsilon, ids (None when absent).\n\n"
        ">>> f = pickplan.read_acronym('bracket.h5'); f['transforms'].shape");
  m.def("build_database", &build_database, py::arg("manifest"), py::arg("hand"),
        py::arg("planner"), py::arg("db"), py::arg("n") = 20, py::arg("max_candidates") = 2000,
        py::arg("seed") = 0, py::arg("preshape") = "", py::arg("shard") = "0/1",
        py::arg("object_budget_s") = 600.0, py::arg("budget_s") = 86400.0,
        py::arg("retry_incomplete") = false,
        "`pickplan db build`: plans every object of the manifest's shard ('I/N') into the "
        "database file `db` (docs/scale.md). Returns the CLI's JSON keys: shard_objects, counts, "
        "problems, grasps_added, objects [{index, line, path, id, status, ...}].\n\n"
        ">>> r = pickplan.build_database('parts.txt', pickplan.Hand('franka_hand'), 'antipodal',"
        " 'parts.db', n=20)");
  m.def("merge_databases", &merge_databases, py::arg("inputs"), py::arg("out"),
        "`pickplan db merge`: adds every run of `inputs` to `out` (created if missing); runs "
        "already complete there are not copied again. Returns runs_added, runs_completed, "
        "runs_present, runs_unfinished, grasps_added.");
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
  add_export(m);
}

}  // namespace pickplan::python
