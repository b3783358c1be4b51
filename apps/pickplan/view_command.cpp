// `pickplan view`: the object, its grasps, a robot and a scene in the browser (served on
// 127.0.0.1, or exported as a stand-alone page + GLB).
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "pickplan/collision/mbm.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/viewer/grasp_record.hpp"
#include "pickplan/viewer/page.hpp"
#include "pickplan/viewer/server.hpp"
#include "pickplan/viewer/view_scene.hpp"
#include "stored_grasp.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct ViewOptions {
  std::string object, unit = "auto", grasps, db, db_object, hand, robot, q, trajectory, scene;
  std::string object_pose, host = "127.0.0.1", export_dir;
  std::vector<std::string> packages;
  int port = 8765;
  double serve_for = 0, budget = 60;
};

/// What the grasps come with: their hand, and the object they were planned on.
struct GraspSource {
  std::optional<hand::HandModel> hand;
  std::vector<viewer::ViewGrasp> grasps;
  std::optional<geometry::MeshLoadResult> mesh;
  std::string object;  ///< the object's mesh file or name
};

json parse_json_file(const std::string& flag, const std::string& path, const std::string& what) {
  std::string text;
  try {
    text = read_regular_file(path, what);
  } catch (const InputError& e) {
    throw InputError(flag + " " + e.what());
  }
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(flag + " " + path + ": not JSON (" + e.what() + ")");
  }
}

GraspSource grasps_from_file(const Globals& g, const ViewOptions& o, const Deadline& deadline) {
  const json doc = parse_json_file("--grasps", o.grasps, "grasps JSON");
  std::string hand = o.hand;
  if (hand.empty() && doc.is_object() && doc.contains("hand") && doc["hand"].is_string())
    hand = doc["hand"];
  const json* first = doc.is_array() && !doc.empty() ? &doc[0]
                      : doc.is_object() && doc.contains("grasps") && doc["grasps"].is_array() &&
                              !doc["grasps"].empty()
                          ? &doc["grasps"][0]
                          : &doc;
  if (hand.empty() && first->is_object() && first->contains("hand") && (*first)["hand"].is_string())
    hand = (*first)["hand"];
  if (hand.empty())
    throw InputError("--grasps " + o.grasps +
                     ": names no hand; give the hand the grasps were "
                     "planned with (--hand NAME)");
  GraspSource s;
  s.hand = hand::load_hand_by_name(hand);
  for (const auto& c : read_grasp_cases(o.grasps, std::nullopt, *s.hand))
    s.grasps.push_back(
        viewer::grasp_from_record(c.record, c.index, c.pose, c.preshape_q, s.hand->dof(),
                                  "--grasps " + o.grasps + ": grasp " + std::to_string(c.index)));
  if (s.grasps.empty()) throw InputError("--grasps " + o.grasps + ": holds no grasp");
  s.object = o.object;
  if (s.object.empty() && doc.is_object() && doc.contains("object") && doc["object"].is_string()) {
    s.object = doc["object"];
    std::error_code ec;
    if (!fs::is_regular_file(s.object, ec))  // `grasps show` names the object, not its file
      throw InputError("--grasps " + o.grasps + ": its object '" + s.object +
                       "' is not a mesh file here; give the mesh (pickplan view OBJECT --grasps "
                       "FILE)");
  }
  if (s.object.empty())
    throw InputError("--grasps " + o.grasps +
                     ": names no object; give its mesh (pickplan view "
                     "OBJECT --grasps FILE)");
  s.mesh = load_object_mesh(g, s.object, o.unit, deadline);
  return s;
}

viewer::ViewGrasp grasp_from_db(const db::StoredGrasp& s) {
  const auto& gr = s.grasp;
  viewer::ViewGrasp v;
  v.index = gr.id;
  v.pose = gr.pose;
  v.q =
      gr.final_q.size() == gr.preshape_q.size() && !gr.final_q.empty() ? gr.final_q : gr.preshape_q;
  v.epsilon = gr.quality.epsilon;
  v.force_closure = gr.quality.force_closure;
  v.contacts = gr.contacts;
  v.numbers = {{"id", gr.id},
               {"planner", gr.planner},
               {"grasp_type", gr.grasp_type},
               {"preshape", gr.preshape},
               {"run", s.run_id},
               {"seed", gr.seed}};
  for (auto [k, x] : {std::pair{"volume", gr.quality.volume},
                      std::pair{"robust_epsilon", gr.quality.robust_epsilon}})
    v.numbers[k] = std::isfinite(x) ? json(x) : json(nullptr);
  return v;
}

GraspSource grasps_from_db(const Globals& g, const ViewOptions& o) {
  auto d = db::GraspDatabase::open(o.db, db::OpenMode::kReadOnly);
  db::GraspQuery q;
  q.object = o.db_object;
  q.hand = o.hand;
  const auto stored = d.query_grasps(q);
  const std::string hint = "; `pickplan grasps list --db " + o.db + "` shows what it holds";
  if (stored.empty())
    throw InputError("--db " + o.db + ": no grasp" +
                     (o.db_object.empty() ? "" : " of object '" + o.db_object + "'") +
                     (o.hand.empty() ? "" : " with hand '" + o.hand + "'") + hint);
  std::set<std::string> objects, hands;
  for (const auto& s : stored) {
    objects.insert(s.object_name);
    hands.insert(s.grasp.hand);
  }
  if (objects.size() > 1 || hands.size() > 1) {
    std::string names;
    for (const auto& n : objects.size() > 1 ? objects : hands)
      names += (names.empty() ? "" : ", ") + n;
    throw InputError("--db " + o.db + ": holds grasps of several " +
                     (objects.size() > 1 ? "objects (" + names + "); choose one with --object NAME"
                                         : "hands (" + names + "); choose one with --hand NAME"));
  }
  GraspSource s;
  StoredHands stored_hands(d);
  s.hand = stored_hands.require(stored.front().hand_id, "to draw its grasps");
  s.mesh = load_stored_object(g, d, stored.front().object_id, o.object);
  s.object = stored.front().object_name;
  for (const auto& sg : stored) s.grasps.push_back(grasp_from_db(sg));
  return s;
}

std::vector<double> parse_q(const std::string& text) {
  std::string t = text;
  for (char& c : t)
    if (c == ',') c = ' ';
  std::istringstream in(t);
  std::vector<double> q;
  std::string word;
  while (in >> word) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(word, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != word.size() || !std::isfinite(x))
      throw InputError(
          "--q '" + text + "': '" + word +
          "' is not a finite number (give the "
          "robot's joint values in radians or metres, e.g. --q \"0 -0.78 0 -2.36 0 1.57 0.78\")");
    q.push_back(x);
  }
  return q;
}

/// The trajectory of a trajectory file (`plan --trajectory-out`), of `pickplan plan --json`
/// output (its "trajectory") or of a `pickplan pick --out` plan (approach, then lift).
robot::JointTrajectory load_trajectory(const std::string& path) {
  const json doc = parse_json_file("--trajectory", path, "trajectory JSON");
  const std::string name = "--trajectory " + path;
  if (doc.is_object() && doc.contains("approach") && doc.contains("lift")) {
    auto t = robot::parse_trajectory_json(doc["approach"].dump(), name + " approach");
    const auto lift = robot::parse_trajectory_json(doc["lift"].dump(), name + " lift");
    if (lift.joint_names != t.joint_names)
      throw InputError(name + ": the lift moves other joints than the approach");
    const double t0 = t.duration();
    for (auto p : lift.points) {
      p.time_from_start += t0;
      if (!t.points.empty() && p.time_from_start <= t.points.back().time_from_start) continue;
      t.points.push_back(p);
    }
    return t;
  }
  if (doc.is_object() && doc.contains("status") && !doc.contains("trajectory"))
    throw InputError(name + ": holds no trajectory (status " + doc["status"].dump() +
                     "; `pickplan pick` writes its trajectories with --out FILE)");
  const json& t = doc.is_object() && doc.contains("trajectory") ? doc["trajectory"] : doc;
  return robot::parse_trajectory_json(t.dump(), name);
}

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

int serve(const ViewOptions& o, const viewer::PageAssets& page, const std::string& title,
          const std::string& glb) {
  viewer::ServeSettings s;
  s.host = o.host;
  s.port = o.port;
  viewer::HttpServer server(
      s, {{"/index.html", {"text/html; charset=utf-8", viewer::served_page(page, title)}},
          {"/bundle.js", {"text/javascript; charset=utf-8", page.script}},
          {"/scene.glb", {"model/gltf-binary", glb}}});
  if (server.moved())
    std::cerr << "port " << o.port << " is in use; serving on port " << server.port()
              << " instead\n";
  if (server.address() != "127.0.0.1")
    std::cerr << "warning: serving on " << server.address()
              << ": anyone who can reach this machine can load the page\n";
  std::cout << "pickplan view: " << server.url() << " (Ctrl-C to stop)" << std::endl;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  const Deadline until(o.serve_for > 0 ? o.serve_for : 0);
  server.serve([&] { return !g_stop && !(o.serve_for > 0 && until.expired()); });
  return 0;
}

int run_view(const Globals& g, const ViewOptions& o) {
  if (!(o.budget > 0)) throw InputError("--budget: must be a positive number of seconds");
  if (!o.grasps.empty() && !o.db.empty())
    throw InputError("--grasps and --db both give grasps; drop one");
  if (!o.db_object.empty() && o.db.empty())
    throw InputError("--object names an object of a grasp database; give the database (--db F)");
  if (o.robot.empty() && (!o.q.empty() || !o.trajectory.empty()))
    throw InputError(std::string(o.q.empty() ? "--trajectory" : "--q") +
                     " poses a robot; give it with --robot URDF");
  if (o.object.empty() && o.grasps.empty() && o.db.empty() && o.robot.empty() && o.scene.empty())
    throw InputError(
        "nothing to show: give an OBJECT mesh, --grasps FILE, --db F, --robot URDF "
        "or --scene S.yaml (pickplan view --help)");
  const Deadline deadline = g.deadline(o.budget);
  GraspSource src;
  if (!o.grasps.empty())
    src = grasps_from_file(g, o, deadline);
  else if (!o.db.empty())
    src = grasps_from_db(g, o);
  else if (!o.object.empty()) {
    src.object = o.object;
    src.mesh = load_object_mesh(g, o.object, o.unit, deadline);
  }
  std::optional<robot::RobotModel> robot;
  std::optional<robot::JointTrajectory> trajectory;
  if (!o.robot.empty()) {
    robot = robot::load_urdf(o.robot, urdf_settings(o.packages));
    if (!o.trajectory.empty()) trajectory = load_trajectory(o.trajectory);
  }
  std::optional<collision::Scene> scene;
  if (!o.scene.empty()) scene = collision::load_planning_scene(o.scene);
  if (deadline.expired())
    throw BudgetExceeded("loading took longer than --budget " + std::to_string(o.budget) + " s");
  viewer::ViewContent c;
  c.object_name = src.object;
  if (src.mesh) c.object = &src.mesh->mesh;
  if (!o.object_pose.empty()) c.object_pose = parse_pose_flag(o.object_pose);
  if (src.hand) c.hand = &*src.hand;
  c.grasps = std::move(src.grasps);
  if (robot) c.robot = &*robot;
  if (!o.q.empty()) c.q = parse_q(o.q);
  if (trajectory) c.trajectory = &*trajectory;
  if (scene) c.scene = &*scene;
  c.title = "pickplan view: " + (src.object.empty() ? (robot ? robot->name : o.scene)
                                                    : fs::path(src.object).filename().string());
  const std::string glb = viewer::build_view_glb(c);
  const viewer::PageAssets page = viewer::load_page_assets();  // says how to build it if missing
  if (!o.export_dir.empty()) {
    viewer::export_view(o.export_dir, page, c.title, glb);
    std::cout << "wrote " << (fs::path(o.export_dir) / "index.html").string() << " and "
              << (fs::path(o.export_dir) / "scene.glb").string() << " (" << glb.size()
              << " bytes; the page from " << page.dir.string() << ")\n";
    return 0;
  }
  return serve(o, page, c.title, glb);
}

}  // namespace

void add_view_command(CLI::App& app, Globals& g) {
  auto o = std::make_shared<ViewOptions>();
  auto* c = app.add_subcommand(
      "view", "show an object, its grasps, a robot and a scene in the browser (docs/viewer.md)");
  c->add_option("object", o->object, "object mesh (default: the one the grasps file names)");
  c->add_option("--mesh", o->object, "the same as OBJECT (the mesh of --db grasps)");
  c->add_option("--unit", o->unit, "unit of the object mesh: auto, m, mm, cm, in")
      ->capture_default_str();
  c->add_option("--grasps", o->grasps,
                "grasps JSON: `pickplan grasps plan --json` or `grasps show --json` output");
  c->add_option("--db", o->db, "grasp database: show its grasps (of --object NAME)");
  c->add_option("--object", o->db_object, "with --db: the object's name or hash prefix");
  c->add_option("--hand", o->hand, "the grasps' hand (default: the one the grasps name)");
  c->add_option("--robot", o->robot, "robot URDF to show");
  add_package_option(c, o->packages);
  c->add_option("--q", o->q,
                "robot joint values, \"q1 q2 ...\" in the URDF's joint order (default: zeros)");
  c->add_option("--trajectory", o->trajectory,
                "animate the robot: a trajectory JSON, `pickplan plan --json` output or a "
                "`pickplan pick --out` plan");
  c->add_option("--scene", o->scene, "MoveIt PlanningScene YAML (MotionBenchMaker scene) to show");
  c->add_option("--object-pose", o->object_pose,
                "the object in the world (robot root) frame: \"x y z qx qy qz qw\"");
  c->add_option("--port", o->port, "port to serve on; when in use, the next free one")
      ->capture_default_str();
  c->add_option("--host", o->host,
                "address to serve on; only loopback unless given (0.0.0.0: every interface)")
      ->capture_default_str();
  c->add_option("--export", o->export_dir,
                "write DIR/index.html (opens from file://) and DIR/scene.glb instead of serving");
  c->add_option("--serve-for", o->serve_for, "stop serving after S seconds (default: until Ctrl-C)")
      ->check(kPositiveSeconds);
  c->add_option("--budget", o->budget, "wall-clock budget for loading, s")->capture_default_str();
  c->footer(
      "Serves on http://127.0.0.1:PORT/ until Ctrl-C; the URL is printed on stdout.\n"
      "Exit 0 ok, 2 bad input (or the page not built: see docs/viewer.md).\n"
      "Examples:\n"
      "  pickplan grasps plan data/objects/bracket.stl --hand franka_hand --planner antipodal "
      "--json > g.json\n"
      "  pickplan view --grasps g.json\n"
      "  pickplan view --robot data/robots/panda/panda.urdf --q \"0 -0.78 0 -2.36 0 1.57 0.78 "
      "0.04\" --scene data/scenes/panda_table.yaml\n"
      "  pickplan view --grasps g.json --export view/   # then open view/index.html");
  c->callback([o, &g] { g.exit_code = guarded(g, [&] { return run_view(g, *o); }); });
}

}  // namespace pickplan::cli
