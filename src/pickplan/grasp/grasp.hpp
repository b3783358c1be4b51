#pragma once
// Grasp: the record every planner produces, the database stores and later modules (motion,
// simulation, pipeline) consume. Everything is in the OBJECT frame (the mesh's own frame,
// metres) unless a field says otherwise.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "pickplan/hand/closing.hpp"

namespace pickplan::grasp {

using robot::Pose;
using robot::Vec3;

struct GraspQuality {
  bool force_closure = false;
  double epsilon = 0;  ///< Ferrari–Canny ε (norm below), 0 when not force closure
  std::string norm = "L1";
  /// Wrench-space volume; NaN = not computed (planners skip it, and it is not computed for
  /// grasps without force closure).
  double volume = std::numeric_limits<double>::quiet_NaN();
  /// Mean ε under sampled perturbations (hand pose, object pose, friction); NaN = not computed.
  double robust_epsilon = std::numeric_limits<double>::quiet_NaN();
  int robust_samples = 0;  ///< samples behind robust_epsilon (0 = not computed)
  /// physics_score (what ranks grasps); NaN = not computed.
  double score = std::numeric_limits<double>::quiet_NaN();
};

struct Grasp {
  std::int64_t id = -1;    ///< database id (-1: not stored)
  std::string hand;        ///< hand name (HandModel::name)
  std::string grasp_type;  ///< taxonomy entry, e.g. "power_cylindrical", "precision_pinch"
  /// Where the approach started and along which direction (unit, from the hand toward the
  /// object), and the hand's roll about that direction (rad), as the planner proposed it.
  Vec3 start_point = Vec3::Zero();
  Vec3 approach = Vec3::UnitZ();
  double roll = 0;
  std::string preshape;            ///< named preshape the hand opened to
  std::vector<double> preshape_q;  ///< its joint values (size hand dof)
  std::vector<double> final_q;     ///< joint values after closing
  Pose pose = Pose::Identity();    ///< final TCP pose in the object frame
  std::vector<hand::HandContact> contacts;
  GraspQuality quality;
  std::string planner;           ///< generator name, e.g. "surface-normal", "medial-grid"
  std::string planner_settings;  ///< the generator's settings as JSON text
  std::uint64_t seed = 0;        ///< seed of the run that produced it
  int candidate_index = -1;      ///< index of the candidate within that run
  int rank = 0;                  ///< 1 = best of its list by physics_score; 0 = not ranked
};

/// How grasps are ranked. The score is ε discounted by the distance d from the object's centre
/// of mass to the centroid of the contacts, score = ε / (1 + d / com_length): gravity's torque
/// about the grip grows with d, and grasps far from the centre of mass pivot out of the hand
/// under the lift-and-shake test while their ε (about the centre of mass, unit-free) looks
/// good. com_length was chosen on bench_sim_agreement's 1,020 simulated YCB grasps (ROC AUC
/// of the score 0.89 against ε's 0.86, flat for com_length 1–12 cm); docs/simulation.md.
struct RankSettings {
  double com_length = 0.02;  ///< m
};
double physics_score(const Grasp& g, const Vec3& center_of_mass, const RankSettings& s = {});

/// Scores each grasp (quality.score), sorts the list by score, best first (ties keep their
/// order), and numbers them (rank 1 = best).
void rank_grasps(std::vector<Grasp>& grasps, const Vec3& center_of_mass,
                 const RankSettings& s = {});

/// Distance between two hand poses: translation (m) and rotation angle (rad).
struct PoseDistance {
  double translation = 0;
  double rotation = 0;
};
PoseDistance pose_distance(const Pose& a, const Pose& b);

/// Two grasps are distinct when their hand poses differ by at least `min_translation` or at
/// least `min_rotation` (defaults: 1 cm, 15°).
struct DistinctSettings {
  double min_translation = 0.01;
  double min_rotation = 15.0 * M_PI / 180.0;
};
bool distinct(const Pose& a, const Pose& b, const DistinctSettings& s = {});

}  // namespace pickplan::grasp
