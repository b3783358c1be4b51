#pragma once
// What the grasp commands need beyond a stored grasp's own fields: the hand it was planned
// with and the object mesh, found again from the database's hand and object records.
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "commands.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::cli {

/// The hand of a stored grasp: loaded from the hand file the database names when it still
/// exists, else the shipped hand of that name. `problem` says why there is no model (the file
/// is gone and no shipped hand has the name, or it does not load) or, with a model, that the
/// file changed since the grasps were stored (its hash differs).
struct StoredHand {
  std::optional<hand::HandModel> model;
  std::string problem;
};

/// Loads each hand of a database once (by hand id).
class StoredHands {
 public:
  explicit StoredHands(const db::GraspDatabase& d) : db_(d) {}
  const StoredHand& get(std::int64_t hand_id);
  /// The model, or InputError naming the hand, the problem and the fix (`what` says what it
  /// is needed for). A changed hand file is a warning on stderr, once per hand.
  const hand::HandModel& require(std::int64_t hand_id, const std::string& what);
  /// The hand's link names by index (empty when the hand cannot be loaded; a warning on
  /// stderr once per hand then, or when its file changed).
  const std::vector<std::string>& link_names(std::int64_t hand_id);

 private:
  const db::GraspDatabase& db_;
  std::map<std::int64_t, StoredHand> hands_;
  std::map<std::int64_t, std::vector<std::string>> links_;
};

/// The object mesh of a stored grasp: `mesh_flag` when given, else the file the database
/// recorded, read in the unit it was stored in; InputError when it is missing or its
/// triangles are not the stored object's (hash differs).
geometry::MeshLoadResult load_stored_object(const Globals& g, const db::GraspDatabase& d,
                                            std::int64_t object_id, const std::string& mesh_flag);

}  // namespace pickplan::cli
