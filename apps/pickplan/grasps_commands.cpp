// `pickplan grasps ...`: list, show, export (the grasp database). `grasps plan` registers
// itself into the same group through grasps_group().
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "commands.hpp"
#include "json_output.hpp"
#include "moveit_export.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/db/acronym.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/db/graspit.hpp"
#include "pickplan/geometry/rotation.hpp"
#include "stored_grasp.hpp"

namespace pickplan::cli {

std::string default_db_path(const std::string& flag) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv("PICKPLAN_DB");
  if (env != nullptr && *env != '\0') return env;
  return "pickplan.db";
}

CLI::App* grasps_group(CLI::App& app) {
  for (auto* sub : app.get_subcommands({})) {
    if (sub->get_name() == "grasps") return sub;
  }
  auto* g = app.add_subcommand("grasps", "plan grasps and use the grasp database");
  g->require_subcommand(1);
  return g;
}

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using db::Vec3;

struct Filter {
  std::string db, object, hand, planner;
  std::int64_t run = -1;
  bool fc_only = false;
  std::int64_t limit = -1;
};

db::GraspQuery to_query(const Filter& f) {
  db::GraspQuery q;
  q.object = f.object;
  q.hand = f.hand;
  q.planner = f.planner;
  q.run_id = f.run;
  q.force_closure_only = f.fc_only;
  q.limit = f.limit;
  return q;
}

db::GraspDatabase open_db(const std::string& flag) {
  return db::GraspDatabase::open(default_db_path(flag), db::OpenMode::kReadOnly);
}

json summary_json(const db::StoredGrasp& s) {
  const auto& g = s.grasp;
  return {{"id", g.id},
          {"object", s.object_name},
          {"object_hash", s.object_hash},
          {"hand", g.hand},
          {"planner", g.planner},
          {"run", s.run_id},
          {"seed", g.seed},
          {"candidate_index", g.candidate_index},
          {"grasp_type", g.grasp_type},
          {"force_closure", g.quality.force_closure},
          {"epsilon", number_or_null(g.quality.epsilon)},
          {"volume", number_or_null(g.quality.volume)},
          {"contacts", g.contacts.size()}};
}

json full_json(const db::StoredGrasp& s, const std::vector<std::string>& links) {
  const auto& g = s.grasp;
  json j = summary_json(s);
  j["planner_settings"] = json_or_text(g.planner_settings);
  j["start_point_m"] = vec_json(g.start_point);
  j["approach"] = vec_json(g.approach);
  j["roll_rad"] = g.roll;
  j["preshape"] = g.preshape;
  j["joint_names"] = s.joint_names;
  j["preshape_q"] = g.preshape_q;
  j["final_q"] = g.final_q;
  j["pose"] = pose_json(g.pose);
  j["contacts"] = contacts_json(g.contacts, links);
  j["quality"] = {{"force_closure", g.quality.force_closure},
                  {"epsilon", number_or_null(g.quality.epsilon)},
                  {"norm", g.quality.norm},
                  {"volume", number_or_null(g.quality.volume)},
                  {"robust_epsilon", number_or_null(g.quality.robust_epsilon)},
                  {"robust_samples", g.quality.robust_samples}};
  return j;
}

int run_list(const Globals& g, const Filter& f) {
  const auto d = open_db(f.db);
  const auto gs = d.query_grasps(to_query(f));
  if (g.json) {
    json a = json::array();
    for (const auto& s : gs) a.push_back(summary_json(s));
    std::cout << json{{"db", d.path().string()}, {"count", gs.size()}, {"grasps", a}}.dump(2)
              << "\n";
  } else if (gs.empty()) {
    std::cout << "no grasps match in " << d.path().string() << "\n";
  } else {
    std::printf("%8s  %-16s %-14s %-15s %6s %3s %10s %10s\n", "id", "object", "hand", "planner",
                "run", "fc", "epsilon", "volume");
    for (const auto& s : gs) {
      const auto& q = s.grasp.quality;
      char volume[32] = "-";  // not computed
      if (std::isfinite(q.volume)) std::snprintf(volume, sizeof volume, "%.3g", q.volume);
      std::printf("%8lld  %-16.16s %-14.14s %-15.15s %6lld %3s %10.5f %10s\n",
                  static_cast<long long>(s.grasp.id), s.object_name.c_str(), s.grasp.hand.c_str(),
                  s.grasp.planner.c_str(), static_cast<long long>(s.run_id),
                  q.force_closure ? "yes" : "no", q.epsilon, volume);
    }
    std::printf("%zu grasp%s\n", gs.size(), gs.size() == 1 ? "" : "s");
  }
  return gs.empty() ? 1 : 0;
}

int run_show(const Globals& g, const std::string& db_flag, std::int64_t id) {
  const auto d = open_db(db_flag);
  const auto s = d.get_grasp(id);
  if (!s) {
    throw InputError("grasp " + std::to_string(id) + ": no such id in " + d.path().string() +
                     "; `pickplan grasps list` shows the ids");
  }
  const auto run = d.run(s->run_id);
  StoredHands hands(d);
  const auto& links = hands.link_names(s->hand_id);
  json j = full_json(*s, links);
  if (run) {
    j["run_info"] = {{"id", run->id},
                     {"status", run->status},
                     {"started_at", run->started_at},
                     {"finished_at", run->finished_at},
                     {"attempts", run->attempts},
                     {"time_s", number_or_null(run->summary.time_s)},
                     {"candidates", run->summary.candidates},
                     {"evaluated", run->summary.evaluated},
                     {"force_closure", run->summary.force_closure},
                     {"distinct_fc", run->summary.distinct_fc},
                     {"grasps", run->grasp_count}};
  }
  if (g.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  const auto& gr = s->grasp;
  const auto t = gr.pose.translation();
  const Eigen::Quaterniond q = geometry::output_quaternion(gr.pose.linear());
  std::printf("grasp %lld  object %s (%s)  hand %s\n", static_cast<long long>(gr.id),
              s->object_name.c_str(), s->object_hash.substr(0, 12).c_str(), gr.hand.c_str());
  std::printf("planner        %s  seed %llu  run %lld  candidate %d\n", gr.planner.c_str(),
              static_cast<unsigned long long>(gr.seed), static_cast<long long>(s->run_id),
              gr.candidate_index);
  std::printf("settings       %s\n", gr.planner_settings.c_str());
  std::printf("type           %s  preshape %s\n", gr.grasp_type.c_str(), gr.preshape.c_str());
  std::printf("pose           %.6f %.6f %.6f  q %.6f %.6f %.6f %.6f (x y z qx qy qz qw)\n", t.x(),
              t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  std::printf("approach       %.6f %.6f %.6f  roll %.6f rad\n", gr.approach.x(), gr.approach.y(),
              gr.approach.z(), gr.roll);
  std::printf("force closure  %s  epsilon %.6g (%s)  volume %s\n",
              gr.quality.force_closure ? "yes" : "no", gr.quality.epsilon, gr.quality.norm.c_str(),
              number_or_null(gr.quality.volume).dump().c_str());
  std::printf("contacts       %zu\n", gr.contacts.size());
  for (const auto& c : gr.contacts) {
    const bool known = c.link >= 0 && static_cast<std::size_t>(c.link) < links.size();
    std::printf("  finger %d link %s  at %.6f %.6f %.6f  normal %.4f %.4f %.4f%s\n", c.finger,
                known ? links[static_cast<std::size_t>(c.link)].c_str() : "(unknown)", c.point.x(),
                c.point.y(), c.point.z(), c.normal.x(), c.normal.y(), c.normal.z(),
                c.soft ? "  (soft)" : "");
  }
  return 0;
}

struct ExportOptions {
  Filter filter;
  std::string format = "json";
  std::string out;
  std::string graspit_robot;
  MoveItExportOptions moveit;
};

/// Warns when the selection holds objects that share a name (every YCB mesh is
/// textured_simple_reoriented): their grasps would get the same frame_id.
void warn_shared_names(const std::vector<db::StoredGrasp>& gs) {
  std::map<std::string, std::set<std::string>> hashes;
  for (const auto& s : gs) hashes[s.object_name].insert(s.object_hash);
  for (const auto& [name, hs] : hashes) {
    if (hs.size() < 2) continue;
    std::cerr << "warning: " << hs.size() << " objects are named '" << name
              << "': their grasps share header.frame_id; export each with --object HASH "
                 "--object-name NAME (pickplan grasps list --json shows the hashes)\n";
  }
}

/// Refuses an --out that is the database (the same file by any path, symlink or hard link)
/// or one of SQLite's files beside it: writing there would replace or damage the input.
void refuse_output_over_input(const std::string& out, const fs::path& db_path) {
  std::error_code ec;
  const auto same = [&](const fs::path& a, const fs::path& b) {
    std::error_code e;
    return fs::exists(a, e) && fs::exists(b, e) && fs::equivalent(a, b, e);
  };
  if (same(out, db_path)) {
    throw InputError("--out " + out + " is the database being exported (" + db_path.string() +
                     "); nothing was written — give another output file");
  }
  // Also by name, for sidecars that do not exist right now (-wal/-shm come and go).
  const fs::path out_abs = fs::weakly_canonical(fs::absolute(out, ec), ec);
  const fs::path db_abs = fs::weakly_canonical(fs::absolute(db_path, ec), ec);
  for (const char* suffix : {"-wal", "-shm", "-journal"}) {
    const fs::path side = db_path.string() + suffix;
    if (same(out, side) || (!out_abs.empty() && out_abs == fs::path(db_abs.string() + suffix))) {
      throw InputError("--out " + out + " is SQLite's " + (suffix + 1) + " file of the database " +
                       db_path.string() + "; nothing was written — give another output file");
    }
  }
}

/// Writes `text` to a new temporary file beside `out` (never an existing file) and renames it
/// over `out`: a reader sees the old file or the new one, never half of one.
void write_file_atomically(const std::string& out, const std::string& text) {
  std::string tmpl = out + ".XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    throw InputError(out + ": cannot write here (" + std::strerror(errno) +
                     "); check the folder and its permissions");
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmpl.c_str());
      throw InputError(out + ": write failed (" + std::strerror(err) + "; disk full?)");
    }
    done += static_cast<std::size_t>(n);
  }
  const mode_t mask = ::umask(0);  // mkstemp creates 0600; give the file the usual mode
  ::umask(mask);
  (void)::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmpl.c_str());
    throw InputError(out + ": write failed (" + std::strerror(err) + ")");
  }
  std::error_code ec;
  fs::rename(tmpl, out, ec);
  if (ec) {
    fs::remove(tmpl, ec);
    throw InputError(out + ": cannot replace the file (" + ec.message() + ")");
  }
}

/// The grasps an export writes; empty (after saying so, and {"count": 0} under --json) when
/// none match.
std::vector<db::StoredGrasp> export_selection(const Globals& g, const db::GraspDatabase& d,
                                              const Filter& f) {
  auto gs = d.query_grasps(to_query(f));
  if (gs.empty()) {
    std::cerr << "no grasps match in " << d.path().string() << "; nothing exported\n";
    if (g.json) std::cout << json{{"count", 0}}.dump(2) << "\n";
  }
  return gs;
}

/// `--format acronym`: the selection (one object, one hand) as an ACRONYM-style HDF5 file.
int export_acronym(const Globals& g, const ExportOptions& o) {
  if (o.out.empty()) {
    throw InputError("--format acronym writes an HDF5 file: give --out FILE.h5");
  }
  refuse_output_over_input(o.out, default_db_path(o.filter.db));
  const auto d = open_db(o.filter.db);
  const auto gs = export_selection(g, d, o.filter);
  if (gs.empty()) return 1;
  std::set<std::string> objects, hands_used;
  for (const auto& s : gs) {
    objects.insert(s.object_hash);
    hands_used.insert(s.grasp.hand);
  }
  if (objects.size() > 1 || hands_used.size() > 1) {
    throw InputError("--format acronym: the selection holds " + std::to_string(objects.size()) +
                     " objects and " + std::to_string(hands_used.size()) +
                     " hands; an ACRONYM file holds one object and one gripper — add --object "
                     "NAME|HASH and --hand H (pickplan grasps list shows them)");
  }
  StoredHands hands(d);
  const auto& h = hands.require(gs.front().hand_id, "the ACRONYM export (its palm link frame)");
  const auto obj = d.object(gs.front().object_id);
  db::AcronymFile f;
  f.object_file = obj->source_path;
  f.object_scale = geometry::metres_per_unit(geometry::parse_length_unit(obj->unit));
  if (obj->has_mass_properties) {
    f.object_mass = obj->mass;
    f.object_volume = obj->volume;
    f.object_density = obj->density;
    f.object_com = obj->center_of_mass;
    f.object_inertia = obj->inertia;
  }
  f.object_hash = obj->hash;
  f.gripper = h.name;
  for (const auto& s : gs) {
    f.transforms.push_back((s.grasp.pose * h.tcp.inverse()).matrix());
    f.tcp_transforms.push_back(s.grasp.pose.matrix());
    f.epsilon.push_back(s.grasp.quality.epsilon);
    f.force_closure.push_back(s.grasp.quality.force_closure ? 1 : 0);
    f.volume.push_back(s.grasp.quality.volume);
    f.ids.push_back(s.grasp.id);
  }
  db::write_acronym(o.out, f);
  if (g.json) {
    std::cout << json{{"count", gs.size()}, {"out", o.out}}.dump(2) << "\n";
  } else {
    std::cout << "exported " << gs.size() << " grasp" << (gs.size() == 1 ? "" : "s") << " of "
              << obj->name << " (" << h.name << ") to " << o.out << " (ACRONYM HDF5)\n";
  }
  return 0;
}

/// `--format graspit`: one GraspIt! world file per grasp in the folder --out.
int export_graspit(const Globals& g, const ExportOptions& o) {
  if (o.out.empty()) {
    throw InputError("--format graspit writes one world file per grasp: give --out FOLDER");
  }
  std::error_code ec;
  if (fs::exists(o.out, ec) && !fs::is_directory(o.out, ec)) {
    throw InputError("--out " + o.out + " is a file; --format graspit writes into a folder");
  }
  const auto d = open_db(o.filter.db);
  const auto gs = export_selection(g, d, o.filter);
  if (gs.empty()) return 1;
  fs::create_directories(o.out, ec);
  if (ec) throw InputError("--out " + o.out + ": cannot create the folder (" + ec.message() + ")");
  StoredHands hands(d);
  std::map<std::int64_t, std::string> object_files;  // object id → its source mesh file
  for (const auto& s : gs) {
    const auto& h = hands.require(s.hand_id, "the GraspIt! export (its palm link frame)");
    auto file = object_files.find(s.object_id);
    if (file == object_files.end()) {
      file = object_files.emplace(s.object_id, d.object(s.object_id)->source_path).first;
    }
    db::GraspitWorld w;
    w.object_file = file->second;
    w.robot_file = o.graspit_robot.empty()
                       ? "models/robots/" + h.name + "/" + h.name + ".xml"
                       : o.graspit_robot;
    w.robot_pose = s.grasp.pose * h.tcp.inverse();
    for (int i = 0; i < h.dof(); ++i) {
      const auto& joint = h.kinematics.joints[h.kinematics.q_joints[i]];
      const double q = s.grasp.final_q.at(i);
      w.dof_values.push_back(joint.type == robot::JointType::kPrismatic ? 1000.0 * q : q);
    }
    write_file_atomically((fs::path(o.out) / (s.object_name + "_" + std::to_string(s.grasp.id) + ".xml")).string(),
                          db::write_graspit_world(w));
  }
  if (g.json) {
    std::cout << json{{"count", gs.size()}, {"out", o.out}}.dump(2) << "\n";
  } else {
    std::cout << "exported " << gs.size() << " GraspIt! world file" << (gs.size() == 1 ? "" : "s")
              << " to " << o.out << "/\n";
  }
  return 0;
}

int run_export(const Globals& g, const ExportOptions& o) {
  if (o.format == "acronym") return export_acronym(g, o);
  if (o.format == "graspit") return export_graspit(g, o);
  if (o.format != "json") {
    throw InputError("--format " + o.format +
                     ": use json (moveit_msgs/Grasp-shaped), acronym (HDF5, --out FILE.h5) or graspit "
                     "(world files, --out FOLDER)");
  }
  const auto& m = o.moveit;
  if (!(m.approach_distance >= 0) || !(m.min_distance >= 0) ||
      m.min_distance > m.approach_distance || !std::isfinite(m.approach_distance)) {
    throw InputError(
        "--approach-distance / --min-distance: need 0 <= min-distance <= approach-distance (m)");
  }
  if (!o.out.empty()) refuse_output_over_input(o.out, default_db_path(o.filter.db));
  const auto d = open_db(o.filter.db);
  const auto gs = export_selection(g, d, o.filter);
  if (gs.empty()) return 1;
  json a = json::array();
  StoredHands hands(d);
  std::set<std::int64_t> unmounted;
  for (const auto& s : gs) {
    const auto& h = hands.require(s.hand_id, "the MoveIt export");
    if (h.mount.parent_link.empty() && unmounted.insert(s.hand_id).second) {
      std::cerr << "warning: hand '" << h.name << "' (" << h.yaml.string()
                << ") has no mount: grasp_pose is its palm link '"
                << h.kinematics.links[h.palm_link].name
                << "' and the joint names are the hand's own; add mount: to the hand file for "
                   "the robot's (docs/hands.md)\n";
    }
    a.push_back(moveit_grasp(s, h, o.moveit));
  }
  if (o.moveit.object_name.empty()) warn_shared_names(gs);
  const json doc = {{"format", "pickplan-moveit-grasps"},
                    {"version", 1},
                    {"db", d.path().string()},
                    {"count", gs.size()},
                    {"grasps", a}};
  if (o.out.empty()) {
    std::cout << doc.dump(2) << "\n";
    return 0;
  }
  write_file_atomically(o.out, doc.dump(2) + "\n");
  if (g.json) {
    std::cout << json{{"count", gs.size()}, {"out", o.out}}.dump(2) << "\n";
  } else {
    std::cout << "exported " << gs.size() << " grasp" << (gs.size() == 1 ? "" : "s") << " to "
              << o.out << "\n";
  }
  return 0;
}

void add_filter_options(CLI::App* c, Filter& f) {
  c->add_option("--object", f.object, "object name, mesh hash or hash prefix (>= 6 hex digits)");
  c->add_option("--hand", f.hand, "hand name");
  c->add_option("--planner", f.planner, "planner name");
  c->add_option("--run", f.run, "planner run id")->check(kDatabaseId);
  c->add_flag("--fc", f.fc_only, "force-closure grasps only");
  c->add_option("--limit", f.limit, "at most this many, best first (default: all)")
      ->check(integer_in(1, INT64_MAX));
}

constexpr const char* kDbHelp =
    "grasp database: a SQLite file or a postgresql:// URL (default: $PICKPLAN_DB, else "
    "pickplan.db in the working directory)";

}  // namespace

void add_grasps_commands(CLI::App& app, Globals& g) {
  auto* grasps = grasps_group(app);

  auto lf = std::make_shared<Filter>();
  auto* list = grasps->add_subcommand("list", "list stored grasps, best first");
  list->add_option("--db", lf->db, kDbHelp);
  add_filter_options(list, *lf);
  list->add_flag("--json", g.json, "print JSON for machines");
  list->footer(
      "Example:\n  pickplan grasps list --db grasps.db --object bracket --hand franka_hand --fc\n"
      "Order: force closure first, then epsilon, then volume (descending).\n"
      "Exit codes: 0 grasps listed, 1 none match, 2 bad input (missing or foreign db file).");
  list->callback([&g, lf] { g.exit_code = guarded(g, [&] { return run_list(g, *lf); }); });

  struct ShowOptions {
    std::string db;
    std::int64_t id = -1;
  };
  auto so = std::make_shared<ShowOptions>();
  auto* show = grasps->add_subcommand("show", "show every stored field of one grasp");
  show->add_option("ID", so->id, "grasp id (from `grasps list`)")->required()->check(kDatabaseId);
  show->add_option("--db", so->db, kDbHelp);
  show->add_flag("--json", g.json, "print JSON for machines");
  show->footer(
      "Example:\n  pickplan grasps show 17 --db grasps.db --json\n"
      "Exit codes: 0 shown, 2 unknown id or bad database file.");
  show->callback(
      [&g, so] { g.exit_code = guarded(g, [&] { return run_show(g, so->db, so->id); }); });

  auto eo = std::make_shared<ExportOptions>();
  auto* ex = grasps->add_subcommand(
      "export", "export grasps: moveit_msgs/Grasp-shaped JSON (with pickplan's extras), ACRONYM HDF5, GraspIt! worlds");
  ex->add_option("--db", eo->filter.db, kDbHelp);
  ex->add_option("--format", eo->format, "output format: json (moveit_msgs/Grasp), acronym (HDF5), graspit (world XML)")
      ->capture_default_str();
  ex->add_option("--graspit-robot", eo->graspit_robot,
                 "with --format graspit: the GraspIt! robot file the worlds name (default "
                 "models/robots/HAND/HAND.xml)");
  add_filter_options(ex, eo->filter);
  ex->add_option("--out", eo->out, "write to this file (default: stdout)");
  ex->add_option("--object-name", eo->moveit.object_name,
                 "header.frame_id and allowed_touch_objects: the object's name in the planning "
                 "scene (default: the stored name, e.g. the mesh file's stem)");
  ex->add_option("--approach-distance", eo->moveit.approach_distance,
                 "pre_grasp_approach / post_grasp_retreat / post_place_retreat desired_distance "
                 "(m)")
      ->capture_default_str();
  ex->add_option("--min-distance", eo->moveit.min_distance, "their min_distance (m)")
      ->capture_default_str();
  ex->add_option("--max-contact-force", eo->moveit.max_contact_force,
                 "max_contact_force (N; 0 = no limit)")
      ->capture_default_str();
  ex->add_flag("--json", g.json, "print a JSON summary (with --out)");
  ex->footer(
      "Example:\n  pickplan grasps export --db grasps.db --format json --object bracket --out "
      "bracket_grasps.json\n"
      "Format: docs/database.md. Frames: every pose and direction is in the object frame\n"
      "(header.frame_id = the object's name or --object-name); grasp_pose is the pose of the\n"
      "link the hand is mounted on (the hand file's mount:), the postures use the robot's joint\n"
      "names. Exit codes: 0 exported, 1 none match, 2 bad input.");
  ex->callback([&g, eo] { g.exit_code = guarded(g, [&] { return run_export(g, *eo); }); });
}

}  // namespace pickplan::cli
