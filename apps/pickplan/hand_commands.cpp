// `pickplan hand ...`: list, info.
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/suggest.hpp"
#include "pickplan/geometry/rotation.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

int run_list(const Globals& g) {
  json hands = json::array();
  const auto shipped = hand::shipped_hands();
  for (const auto& name : hand::hand_names()) {
    const auto it = shipped.find(name);
    const std::string file =
        it != shipped.end() ? it->second.string() : hand::load_hand_by_name(name).yaml.string();
    hands.push_back({{"name", name}, {"file", file}});
  }
  if (g.json) {
    std::cout << json{{"hands", hands}}.dump(2) << "\n";
  } else {
    for (const auto& h : hands) {
      std::cout << h["name"].get<std::string>() << "  " << h["file"].get<std::string>() << "\n";
    }
  }
  return 0;
}

int run_info(const Globals& g, const std::string& name) {
  const hand::HandModel h = hand::load_hand_by_name(name);
  const auto& K = h.kinematics;
  json joints = json::array();
  for (int qi = 0; qi < K.dof(); ++qi) {
    const auto& j = K.joints[K.q_joints[qi]];
    joints.push_back({{"name", j.name},
                      {"type", std::string(robot::to_string(j.type))},
                      {"lower", j.lower},
                      {"upper", j.upper}});
  }
  json closing = json::array();
  for (const auto& c : h.closing) {
    closing.push_back({{"joint", c.name}, {"direction", c.direction}, {"ratio", c.ratio}});
  }
  json pre = json::object();
  for (const auto& [n, q] : h.preshapes) pre[n] = q;
  const auto& t = h.tcp.translation();
  const Eigen::Quaterniond qt = geometry::output_quaternion(h.tcp.linear());
  json out = {{"name", h.name},
              {"file", h.yaml.string()},
              {"dof", h.dof()},
              {"joints", joints},
              {"closing", closing},
              {"preshapes", pre},
              {"default_preshape", h.default_preshape},
              {"max_aperture_m", h.max_aperture},
              {"tcp",
               {{"parent", K.links[h.palm_link].name},
                {"position", {{"x", t.x()}, {"y", t.y()}, {"z", t.z()}}},
                {"orientation", {{"x", qt.x()}, {"y", qt.y()}, {"z", qt.z()}, {"w", qt.w()}}}}},
              {"contact",
               {{"material", h.material},
                {"friction", h.friction},
                {"model", h.contact == hand::ContactKind::kSoftFinger ? "soft_finger" : "point"},
                {"torsional_friction", h.torsional_friction}}},
              {"grasp_types", h.grasp_types}};
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "hand      " << h.name << " (" << h.dof() << " DoF)\nfile      " << h.yaml.string()
              << "\naperture  " << h.max_aperture << " m\npreshapes";
    for (const auto& [n, q] : h.preshapes) std::cout << " " << n;
    std::cout << " (default " << h.default_preshape << ")\n";
  }
  return 0;
}

}  // namespace

std::string hand_option_help() {
  return "hand name (" + join_names(hand::hand_names()) + ") or hand YAML";
}

void add_hand_commands(CLI::App& app, Globals& g) {
  auto* hand = app.add_subcommand("hand", "hand models: the shipped ones and your own");
  hand->require_subcommand(1);
  auto* list = hand->add_subcommand("list", "list the hands known by name (shipped, registered)");
  list->add_flag("--json", g.json, "print JSON for machines");
  list->footer("Example:\n  pickplan hand list --json");
  list->callback([&g] { g.exit_code = guarded(g, [&] { return run_list(g); }); });
  auto name = std::make_shared<std::string>();
  auto* info = hand->add_subcommand("info", "joints, preshapes, aperture and contact of a hand");
  info->add_option("HAND", *name, hand_option_help())->required();
  info->add_flag("--json", g.json, "print JSON for machines");
  info->footer(
      "Example:\n  pickplan hand info franka_hand --json\n  pickplan hand info my_hand.yaml\n"
      "Exit code 2 when the hand file or its URDF is invalid (file and field named).");
  info->callback([&g, name] { g.exit_code = guarded(g, [&] { return run_info(g, *name); }); });
}

}  // namespace pickplan::cli
