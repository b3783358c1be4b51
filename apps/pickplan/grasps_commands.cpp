// `pickplan grasps ...`: list, show, export (the grasp database). `grasps plan` registers
// itself into the same group through grasps_group().
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "commands.hpp"
#include "json_output.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/db/export.hpp"
#include "pickplan/db/grasp_db.hpp"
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
  db::ExportSettings settings;
};

void print_warning(const std::string& message) { std::cerr << "warning: " << message << "\n"; }

int run_export(const Globals& g, ExportOptions o) {
  auto& s = o.settings;
  s.query = to_query(o.filter);
  s.warn = print_warning;
  db::check_export_settings(s, default_db_path(o.filter.db));
  const auto d = open_db(o.filter.db);
  const auto r = db::export_grasps(d, s);
  if (r.count == 0) {
    std::cerr << "no grasps match in " << d.path().string() << "; nothing exported\n";
    if (g.json) std::cout << json{{"count", 0}}.dump(2) << "\n";
    return 1;
  }
  if (s.format == "json" && s.out.empty()) {
    std::cout << r.text;
    return 0;
  }
  const char* plural = r.count == 1 ? "" : "s";
  if (g.json) {
    std::cout << json{{"count", r.count}, {"out", s.out}}.dump(2) << "\n";
  } else if (s.format == "acronym") {
    std::cout << "exported " << r.count << " grasp" << plural << " of " << r.object << " ("
              << r.hand << ") to " << s.out << " (ACRONYM HDF5)\n";
  } else if (s.format == "graspit") {
    std::cout << "exported " << r.count << " GraspIt! world file" << plural << " to " << s.out
              << "/\n";
  } else {
    std::cout << "exported " << r.count << " grasp" << plural << " to " << s.out << "\n";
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
  ex->add_option("--format", eo->settings.format, "output format: json (moveit_msgs/Grasp), acronym (HDF5), graspit (world XML)")
      ->capture_default_str();
  ex->add_option("--graspit-robot", eo->settings.graspit_robot,
                 "with --format graspit: the GraspIt! robot file the worlds name (default "
                 "models/robots/HAND/HAND.xml)");
  add_filter_options(ex, eo->filter);
  ex->add_option("--out", eo->settings.out, "write to this file (default: stdout)");
  ex->add_option("--object-name", eo->settings.object_name,
                 "header.frame_id and allowed_touch_objects: the object's name in the planning "
                 "scene (default: the stored name, e.g. the mesh file's stem)");
  ex->add_option("--approach-distance", eo->settings.approach_distance,
                 "pre_grasp_approach / post_grasp_retreat / post_place_retreat desired_distance "
                 "(m)")
      ->capture_default_str();
  ex->add_option("--min-distance", eo->settings.min_distance, "their min_distance (m)")
      ->capture_default_str();
  ex->add_option("--max-contact-force", eo->settings.max_contact_force,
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
