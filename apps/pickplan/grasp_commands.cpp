// `pickplan grasp ...`: eval.
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/evaluate.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct EvalOptions {
  std::string object, unit = "auto", hand, pose, preshape = "open";
  bool approach = false;
};

hand::Pose parse_pose(const std::string& text) {
  std::istringstream in(text);
  double v[7];
  for (double& x : v) {
    if (!(in >> x) || !std::isfinite(x)) {
      throw InputError("--pose '" + text + "': expected 7 finite numbers \"x y z qx qy qz qw\"");
    }
  }
  std::string extra;
  if (in >> extra) throw InputError("--pose '" + text + "': more than 7 numbers");
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    throw InputError("--pose '" + text + "': the quaternion (qx qy qz qw) is not unit length");
  }
  hand::Pose p = hand::Pose::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = geometry::Vec3(v[0], v[1], v[2]);
  return p;
}

int run_eval(const Globals& g, const EvalOptions& o) {
  const hand::Pose pose = parse_pose(o.pose);
  geometry::MeshLoadSettings ls;
  ls.unit = geometry::parse_length_unit(o.unit);
  const auto loaded = geometry::load_mesh(o.object, ls);
  if (!loaded.mesh.all_finite()) throw InputError(o.object + ": the mesh has NaN/Inf vertices");
  const auto h = hand::load_hand_by_name(o.hand);
  const geometry::MeshBvh bvh(loaded.mesh);
  const auto info = grasp::object_frame_info(loaded.mesh);
  grasp::GraspEvalSettings s;
  s.closing.preshape = o.preshape;
  s.approach = o.approach;
  quality::QualityWorkspace ws;
  const auto e = grasp::evaluate_grasp(h, loaded.mesh, bvh, info, pose, s, ws);
  json contacts = json::array();
  for (std::size_t i = 0; i < e.closing.contacts.size(); ++i) {
    const auto& c = e.closing.contacts[i];
    contacts.push_back({{"point_m", {c.point.x(), c.point.y(), c.point.z()}},
                        {"normal", {c.normal.x(), c.normal.y(), c.normal.z()}},
                        {"link", h.kinematics.links[c.link].name},
                        {"finger", c.finger},
                        {"model", c.soft ? "soft_finger" : "point"}});
  }
  json out = {{"object", o.object},
              {"hand", h.name},
              {"preshape", o.preshape},
              {"contacts", contacts},
              {"force_closure", e.quality.force_closure},
              {"epsilon", e.quality.epsilon},
              {"volume", e.volume},
              {"collision", e.closing.collision},
              {"collision_link", e.closing.collision_link},
              {"fingers_touching",
               std::count(e.closing.finger_touched.begin(), e.closing.finger_touched.end(), true)},
              {"finger_travel_m", e.closing.finger_travel},
              {"joint_values", e.closing.q},
              {"valid", e.valid},
              {"center_of_mass_m",
               {info.center_of_mass.x(), info.center_of_mass.y(), info.center_of_mass.z()}},
              {"torque_radius_m", info.max_radius},
              {"approach", o.approach},
              {"approach_travel_m", e.closing.approach_travel},
              {"retries", e.closing.retries},
              {"closing_time_s", e.closing.time_s}};
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "contacts       " << contacts.size() << "\nforce closure  "
              << (e.quality.force_closure ? "yes" : "no") << "\nepsilon        "
              << e.quality.epsilon << "\nvolume         " << e.volume << "\ncollision      "
              << (e.closing.collision ? "yes (" + e.closing.collision_link + ")"
                                      : std::string("no"))
              << "\n";
  }
  return 0;
}

}  // namespace

void add_grasp_commands(CLI::App& app, Globals& g) {
  auto* grasp = app.add_subcommand("grasp", "evaluate grasps");
  grasp->require_subcommand(1);
  auto o = std::make_shared<EvalOptions>();
  auto* ev = grasp->add_subcommand(
      "eval", "place the hand's TCP at a pose in the object frame, close to contact, score it");
  ev->add_option("OBJECT", o->object, "object mesh")->required();
  ev->add_option("--unit", o->unit, "unit of the mesh file: auto, m, cm, mm, in")
      ->capture_default_str();
  ev->add_option("--hand", o->hand, "shipped hand name or hand YAML")->required();
  ev->add_option("--pose", o->pose, "TCP pose in the object frame: \"x y z qx qy qz qw\" (m)")
      ->required();
  ev->add_option("--preshape", o->preshape, "preshape to open to")->capture_default_str();
  ev->add_flag("--approach", o->approach,
               "the pose is where the approach starts: move along the TCP's z axis to the first "
               "contact, then close (power: at contact; precision: 1 cm short of it)");
  ev->add_flag("--json", g.json, "print JSON for machines");
  ev->footer(
      "Example (approach from above, fingers closing along y):\n"
      "  pickplan grasp eval data/objects/bracket.stl --hand franka_hand \\\n"
      "      --pose \"0.002 0.015 0 1 0 0 0\" --json\n"
      "Barrett-like hand approaching a part from 20 cm above:\n"
      "  pickplan grasp eval data/objects/bracket.stl --hand barrett_bh8 \\\n"
      "      --preshape power_cylindrical --approach --pose \"0.02 0.015 0.2 1 0 0 0\" --json\n"
      "Without --approach the hand closes where it is placed. Exit code 2 on bad input.");
  ev->callback([&g, o] { g.exit_code = guarded(g, [&] { return run_eval(g, *o); }); });
}

}  // namespace pickplan::cli
