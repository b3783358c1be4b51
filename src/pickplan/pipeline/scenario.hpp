#pragma once
// A pick scenario: a robot on its base, the hand at its flange, fixtures (tables, printer beds:
// obstacles for the arm and supports for the parts) and the parts resting on them. Read from
// a YAML file (docs/pick.md, data/scenarios/).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pickplan/sim/grasp_sim.hpp"

namespace pickplan::pipeline {

using robot::Pose;
using robot::Vec3;

struct ScenarioPart {
  std::string name;
  std::filesystem::path mesh;
  std::string unit = "auto";  ///< as `--unit`
  /// m: scale the mesh uniformly so its largest bounding-box extent is this (0: as loaded),
  /// e.g. normalised CGAL parts printed 60 mm long.
  double size = 0;
  double mass = 0.05;         ///< kg
  /// Resting pose in the world. A part placed `on` a support stands with its lowest point on
  /// the support's top face (its z computed when loaded).
  Pose pose = Pose::Identity();
  std::string on;  ///< the support fixture it rests on (empty: `pose` as given)
  /// On a support: "as_given" (the mesh's own orientation, turned by `pose`) or "stable"
  /// (first turned onto its most stable face, geometry::stable_placements, then by `pose`).
  std::string rest = "as_given";
};

struct Scenario {
  std::string name;
  std::filesystem::path file;
  std::filesystem::path urdf, srdf;
  std::string group;        ///< SRDF planning group that moves (empty: every joint)
  std::string flange_link;  ///< the hand hangs here
  std::string tcp_link;     ///< the arm's link at the hand's TCP
  Pose base = Pose::Identity();  ///< the arm's root in the world (the chosen position's)
  /// Named places for the arm's root (e.g. left / front / right of a printer), in file order;
  /// empty: `base` only. with_position picks one.
  std::vector<std::pair<std::string, Pose>> positions;
  std::string position;  ///< the chosen one (empty: none named)
  std::map<std::string, double> start;  ///< joint values at the start (others 0 / in limits)
  /// Hands that can be mounted (shipped names or hand YAML paths), the first by default;
  /// with_hand picks one.
  std::vector<std::string> hands;
  std::string hand;  ///< the one in use
  std::vector<sim::Fixture> fixtures;
  std::vector<ScenarioPart> parts;

  const ScenarioPart& part(const std::string& name) const;  ///< throws InputError naming the parts
  /// A copy with the arm at the named position / with the named hand; InputError naming the
  /// known ones otherwise.
  Scenario with_position(const std::string& name) const;
  Scenario with_hand(const std::string& name) const;
};

/// World height of the top face of the support `part` rests `on`; -inf without one.
double support_top(const Scenario& s, const ScenarioPart& part);
/// The part's resting pose in the world: on its support's top face (lowest point touching)
/// when `on` names one, turned onto its most stable face first for rest: stable; else as
/// given. InputError when rest: stable finds no stable face.
Pose resting_pose(const Scenario& s, const ScenarioPart& part, const geometry::TriangleMesh& mesh);

/// Throws InputError naming the file and the key for missing or malformed entries, unknown
/// keys, missing files, a part `on` an unknown or non-support fixture.
Scenario load_scenario(const std::filesystem::path& yaml);

}  // namespace pickplan::pipeline
