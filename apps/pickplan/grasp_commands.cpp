// `pickplan grasp ...`: eval.
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "grasp_eval.hpp"
#include "json_output.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/grasp/robust.hpp"

namespace pickplan::cli {

using nlohmann::json;

int print_evaluation(const Globals& g, const EvalRequest& q, const json& extra) {
  const auto& h = q.hand;
  const auto& loaded = q.loaded;
  const auto& s = q.settings;
  const geometry::MeshBvh bvh(loaded.mesh);
  const auto info = grasp::object_frame_info(loaded.mesh);
  quality::QualityWorkspace ws;
  const auto e = grasp::evaluate_grasp(h, loaded.mesh, bvh, info, q.pose, s, ws);
  json out = {{"object", q.object},
              {"unit", std::string(geometry::to_string(loaded.unit_assumed))},
              {"unit_guessed", loaded.unit_guessed},
              {"size_warning", loaded.size_warning.empty() ? json() : json(loaded.size_warning)},
              {"hand", h.name},
              {"pose", pose_json(q.pose)},
              {"preshape", s.closing.preshape},
              {"contacts", contacts_json(e.closing.contacts, link_names(h))},
              {"force_closure", e.quality.force_closure},
              {"epsilon", e.quality.epsilon},
              {"volume", number_or_null(e.volume)},
              {"collision", e.closing.collision},
              {"collision_link", e.closing.collision_link},
              {"fingers_touching",
               std::count(e.closing.finger_touched.begin(), e.closing.finger_touched.end(), true)},
              {"finger_travel_m", e.closing.finger_travel},
              {"joint_values", e.closing.q},
              {"valid", e.valid},
              {"center_of_mass_m", vec_json(info.center_of_mass)},
              {"torque_radius_m", info.max_radius},
              {"approach", s.approach},
              {"approach_travel_m", e.closing.approach_travel},
              {"retries", e.closing.retries},
              {"closing_time_s", e.closing.time_s}};
  if (q.robust != nullptr) {
    const grasp::RobustSettings& rs = *q.robust;
    const auto r = grasp::robust_epsilon(h, loaded.mesh, bvh, info, q.pose, s, rs);
    out["robust_epsilon"] = r.mean_epsilon;
    out["robust_fc_fraction"] = r.fc_fraction;
    out["robust_samples"] = r.samples;
    out["seed"] = r.seed;
    out["robust_min_epsilon"] = r.min_epsilon;
    out["robust_max_epsilon"] = r.max_epsilon;
    out["robust_std_epsilon"] = r.std_epsilon;
    out["robust_collision_samples"] = r.collision_samples;
    out["robust_sigmas"] = {{"position_m", rs.position_sigma},
                            {"rotation_rad", rs.rotation_sigma},
                            {"friction", rs.friction_sigma}};
    out["robust_time_s"] = r.time_s;
  }
  for (const auto& [k, v] : extra.items()) out[k] = v;
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "contacts       " << e.closing.contacts.size() << "\nforce closure  "
              << (e.quality.force_closure ? "yes" : "no") << "\nepsilon        "
              << e.quality.epsilon << "\nvolume         " << number_or_null(e.volume).dump()
              << "\ncollision      "
              << (e.closing.collision ? "yes (" + e.closing.collision_link + ")"
                                      : std::string("no"))
              << "\n";
    if (q.robust != nullptr) {
      std::cout << "robust epsilon " << out["robust_epsilon"].get<double>() << " (FC in "
                << out["robust_fc_fraction"].get<double>() * 100 << "% of "
                << out["robust_samples"].get<int>() << " samples, seed "
                << out["seed"].get<std::uint64_t>() << ")\n";
    }
  }
  return 0;
}

namespace {

struct EvalOptions {
  std::string object, unit = "auto", hand, pose, preshape;
  bool approach = false;
  bool robust = false;
  grasp::RobustSettings robust_settings;
};

// Validators whose messages say what a value must be (CLI11's NonNegativeNumber prints the
// range up to DBL_MAX).
const CLI::Validator kFiniteNonNegative(
    [](std::string& v) -> std::string {
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(x) || x < 0) {
        return "'" + v + "' must be a finite number >= 0 (0 turns that error off)";
      }
      return {};
    },
    "NUMBER>=0");

int run_eval(const Globals& g, const EvalOptions& o) {
  const hand::Pose pose = parse_pose_flag(o.pose);
  const auto loaded = load_object_mesh(g, o.object, o.unit);
  if (!loaded.mesh.all_finite()) throw InputError(o.object + ": the mesh has NaN/Inf vertices");
  const auto h = hand::load_hand_by_name(o.hand);
  grasp::GraspEvalSettings s;
  s.closing.preshape = o.preshape.empty() ? h.default_preshape : o.preshape;
  s.approach = o.approach;
  return print_evaluation(
      g, {o.object, loaded, h, pose, s, o.robust ? &o.robust_settings : nullptr}, json::object());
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
  ev->add_option("--hand", o->hand, hand_option_help())->required();
  ev->add_option("--pose", o->pose, "TCP pose in the object frame: \"x y z qx qy qz qw\" (m)")
      ->required();
  ev->add_option("--preshape", o->preshape,
                 "preshape to open to (default: the hand's default_preshape, else 'open')");
  ev->add_flag("--approach", o->approach,
               "the pose is where the approach starts: move along the TCP's z axis to the first "
               "contact, then close (power: at contact; precision: 1 cm short of it)");
  auto* robust = ev->add_flag(
      "--robust", o->robust,
      "also the robust ε: mean ε over perturbed hand pose, object pose and friction, each "
      "sample re-closing the hand (docs/quality.md)");
  auto& rs = o->robust_settings;
  ev->add_option("--robust-samples", rs.samples, "perturbed samples (1 ... 1000000)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000))
      ->needs(robust);
  ev->add_option("--seed", rs.seed, "seed of the perturbations (written to the output)")
      ->capture_default_str()
      ->check(kUnsignedInteger)
      ->needs(robust);
  ev->add_option("--robust-position-sigma", rs.position_sigma,
                 "σ (m) per axis of the hand and object translation errors")
      ->capture_default_str()
      ->check(kFiniteNonNegative)
      ->needs(robust);
  ev->add_option("--robust-rotation-sigma", rs.rotation_sigma,
                 "σ (rad) of the hand and object rotation errors")
      ->capture_default_str()
      ->check(kFiniteNonNegative)
      ->needs(robust);
  ev->add_option("--robust-friction-sigma", rs.friction_sigma, "σ of the friction error")
      ->capture_default_str()
      ->check(kFiniteNonNegative)
      ->needs(robust);
  ev->add_flag("--json", g.json, "print JSON for machines");
  ev->footer(
      "Example (approach from above, fingers closing along y):\n"
      "  pickplan grasp eval data/objects/bracket.stl --hand franka_hand \\\n"
      "      --pose \"0.002 0.015 0 1 0 0 0\" --json\n"
      "Barrett-like hand approaching a part from 20 cm above:\n"
      "  pickplan grasp eval data/objects/bracket.stl --hand barrett_bh8 \\\n"
      "      --preshape power_cylindrical --approach --pose \"0.02 0.015 0.2 1 0 0 0\" --json\n"
      "Robust epsilon (100 perturbed closings, seeded) of a 30 mm ball held at its equator:\n"
      "  pickplan mesh generate sphere ball.obj --radius 0.03\n"
      "  pickplan grasp eval ball.obj --hand franka_hand --pose \"0 0 0 1 0 0 0\" \\\n"
      "      --robust --robust-samples 100 --seed 7 --json\n"
      "Without --approach the hand closes where it is placed. Exit code 2 on bad input.");
  ev->callback([&g, o] { g.exit_code = guarded(g, [&] { return run_eval(g, *o); }); });
}

}  // namespace pickplan::cli
