#pragma once
// HandModel: a hand's kinematics (a URDF) plus the semantics URDF lacks (a small YAML file):
// tool frame (TCP), approach axis, which joints close and how, coupling ratios, named
// preshapes, eigengrasps, aperture, contact material. Format: docs/hands.md.
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "pickplan/robot/robot_model.hpp"

namespace pickplan::hand {

using robot::Pose;
using robot::Vec3;

enum class ContactKind { kPoint, kSoftFinger };

struct ClosingJoint {
  int q_index = -1;      ///< index into the hand's q
  std::string name;      ///< joint name
  double direction = 1;  ///< +1: closing increases the joint value, -1: decreases it
  double ratio = 1;      ///< closing speed relative to the other closing joints
};

/// What a preshape means beyond its joint values (the extended preshape form in the YAML).
struct PreshapeSemantics {
  /// Entries of HandModel::closing that "close" drives from this preshape (empty: all). A pinch
  /// closes only the thumb and the index finger.
  std::vector<int> close;
  /// Precision grasps stop the approach short of contact and close at a distance (stepping
  /// forward when the fingers miss); power grasps approach to contact, then close.
  bool precision = false;
  std::string grasp_type;  ///< taxonomy entry, e.g. "power_spherical" (empty: unspecified)
};

/// How the hand is mounted on a robot (the hand file's `mount:`), for exports to the robot's
/// software (MoveIt grasps).
struct HandMount {
  /// The robot link the hand hangs from (MoveIt's end-effector parent link, e.g. panda_link8);
  /// empty: not given.
  std::string parent_link;
  Pose pose = Pose::Identity();  ///< that link's frame in the palm link (tcp.parent) frame
  /// Hand joint name → the robot's name for it (e.g. finger_joint1 → panda_finger_joint1).
  std::map<std::string, std::string> joints;
};

struct HandModel {
  std::string name;
  std::filesystem::path yaml;         ///< the hand file
  robot::RobotModel kinematics;       ///< from the URDF the YAML names
  int palm_link = -1;                 ///< link the TCP is attached to
  Pose tcp = Pose::Identity();        ///< TCP in the palm link frame: z approach, y closing
  std::vector<ClosingJoint> closing;  ///< joints driven by "close"
  std::map<std::string, std::vector<double>> preshapes;         ///< name → q (every joint)
  std::map<std::string, PreshapeSemantics> preshape_semantics;  ///< one per preshape
  /// The preshape used when none is asked for (planners' candidates, `grasp eval`, `sim
  /// grasp`): the hand file's `default_preshape`, else "open".
  std::string default_preshape = "open";
  std::vector<std::vector<double>> eigengrasps;                 ///< each of size dof()
  double max_aperture = 0;  ///< m, distance between the fingers fully open
  std::string material = "rubber";
  double friction = 0.5;  ///< μ against the object (default material pair)
  ContactKind contact = ContactKind::kPoint;
  double torsional_friction = 0;  ///< γ (m) for soft-finger contacts
  /// m: compliant pads (soft grippers) conform to the object over this depth: every surface
  /// point within it of the pad at first contact touches (a patch of several contacts). 0: rigid.
  double pad_compliance = 0;
  std::vector<std::string> grasp_types;  ///< taxonomy entries the hand supports
  HandMount mount;

  int dof() const { return kinematics.dof(); }
  /// Preshape by name; throws InputError naming the hand and the known preshapes.
  const std::vector<double>& preshape(const std::string& name) const;
};

/// The link where the chain from the palm to `link` leaves the palm (the root of the finger
/// `link` belongs to), or `link` itself when it hangs directly off the palm; -1 for the palm
/// and links above it.
int finger_root(const robot::RobotModel& K, int palm_link, int link);

/// Parallel jaws (every closing joint prismatic): the distance between the fingers fully
/// closed, max_aperture less every finger's travel over its joint range (a pair of surfaces
/// nearer than this is never touched by both); 0 for other hands and for jaws that close fully.
double closed_aperture(const HandModel& hand);

/// Loads a hand YAML (which names its URDF relative to itself). Throws InputError naming the
/// file and the field: missing/unknown keys, a joint the URDF lacks, a closing joint that is
/// fixed or a mimic, a preshape outside the joint limits or of the wrong size, NaN numbers,
/// and every URDF error (cycles, NaN limits, ...).
HandModel load_hand(const std::filesystem::path& yaml);

/// The hands shipped in data/hands (name → YAML path): in $PICKPLAN_DATA/hands, else in
/// share/pickplan/hands beside the installed executable (`cmake --install`), else in the
/// source tree's data/ (set at build time).
std::map<std::string, std::filesystem::path> shipped_hands();

/// The hand registry: every hand known by name is a shipped hand (one folder in data/hands) or
/// a registered kind, a factory that builds the model (in code, or from files it knows).
using HandFactory = std::function<HandModel()>;
/// Adds a hand kind under `name`. Throws InputError when the name is empty or already names a
/// registered or a shipped hand.
void register_hand(const std::string& name, HandFactory factory);
/// Names of every hand known by name (shipped and registered), sorted.
std::vector<std::string> hand_names();
/// A hand by name (shipped or registered) or a path to a hand YAML file. InputError naming the
/// known hands and the nearest name otherwise.
HandModel load_hand_by_name(const std::string& name_or_path);

}  // namespace pickplan::hand
