#pragma once
// SRDF (MoveIt's Semantic Robot Description Format): planning groups, named states, end
// effectors, virtual and passive joints and the disabled collision pairs, read and written
// with tinyxml2 and validated against a RobotModel.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/robot/robot_model.hpp"

namespace pickplan::robot {

struct SrdfChain {
  std::string base_link, tip_link;
  bool operator==(const SrdfChain&) const = default;
};

/// A planning group: the union of its chains, joints, links and subgroups.
struct SrdfGroup {
  std::string name;
  std::vector<SrdfChain> chains;
  std::vector<std::string> joints;
  std::vector<std::string> links;
  std::vector<std::string> subgroups;
  bool operator==(const SrdfGroup&) const = default;
};

struct SrdfJointValue {
  std::string joint;
  std::vector<double> values;  ///< one per joint DoF (several for planar/floating joints)
  bool operator==(const SrdfJointValue&) const = default;
};

/// A named state of a group (`<group_state>`), e.g. "home", "ready", "open".
struct SrdfGroupState {
  std::string name, group;
  std::vector<SrdfJointValue> joints;
  bool operator==(const SrdfGroupState&) const = default;
};

struct SrdfEndEffector {
  std::string name, group, parent_link;
  std::string parent_group;  ///< optional (empty)
  bool operator==(const SrdfEndEffector&) const = default;
};

struct SrdfVirtualJoint {
  std::string name, type, parent_frame, child_link;  ///< type: fixed, floating or planar
  bool operator==(const SrdfVirtualJoint&) const = default;
};

/// A link pair never checked for collision, with the reason (Adjacent, Never, Default, ...).
struct DisabledCollision {
  std::string link1, link2, reason;
  bool operator==(const DisabledCollision&) const = default;
};

struct Srdf {
  std::string robot_name;
  std::vector<SrdfGroup> groups;
  std::vector<SrdfGroupState> group_states;
  std::vector<SrdfEndEffector> end_effectors;
  std::vector<SrdfVirtualJoint> virtual_joints;
  std::vector<std::string> passive_joints;
  std::vector<DisabledCollision> disabled_collisions;

  const SrdfGroup* find_group(std::string_view name) const;  ///< nullptr if absent
  /// The named state `name` of `group` (any group when `group` is empty); nullptr if absent.
  const SrdfGroupState* find_state(std::string_view name, std::string_view group = {}) const;
  bool operator==(const Srdf&) const = default;
};

/// Parses SRDF text. `name` is used in messages ("panda.srdf:12: ..."). With a `model`, every
/// link, joint and group name is checked against it (and against the SRDF's own groups); an
/// unknown name, a chain whose tip is not below its base, a subgroup cycle, a state value of
/// the wrong count or outside the joint limits is an InputError naming the file, line and
/// element — or, when `problems` is given, is appended there and parsing goes on.
/// Malformed XML and missing required attributes always throw.
Srdf parse_srdf(std::string_view xml, std::string_view name, const RobotModel* model = nullptr,
                std::vector<std::string>* problems = nullptr);
/// Reads an SRDF file; see parse_srdf.
Srdf load_srdf(const std::filesystem::path& path, const RobotModel* model = nullptr,
               std::vector<std::string>* problems = nullptr);

/// SRDF text for `srdf`; parse_srdf of it gives back an equal Srdf (values printed with 17
/// significant digits).
std::string write_srdf(const Srdf& srdf);
/// Writes write_srdf(srdf) to `path`; throws InputError when the file cannot be written.
void save_srdf(const Srdf& srdf, const std::filesystem::path& path);

/// Joint indices (into model.joints, moving joints only, topological order) of a group:
/// chain joints from base to tip, listed joints, the parent joints of listed links, and
/// the joints of subgroups. Throws InputError for an unknown group or name.
std::vector<int> group_joints(const Srdf& srdf, const RobotModel& model, std::string_view group);

/// The tip link of a group: the tip of its last chain, else the deepest link of its joints.
/// Throws InputError for an unknown group or a group without joints or chains.
int group_tip_link(const Srdf& srdf, const RobotModel& model, std::string_view group);

/// A full configuration (size model.dof()) from `base` with the joint values of the named
/// state applied. Throws InputError for an unknown state or base of the wrong size.
std::vector<double> state_configuration(const Srdf& srdf, const RobotModel& model,
                                        std::string_view state, std::span<const double> base);

}  // namespace pickplan::robot
