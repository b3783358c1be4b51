#pragma once
// What the grasp commands need beyond a stored grasp's own fields: the hand it was planned
// with (db::StoredHands, warnings on stderr) and the object mesh, found again from the
// database's hand and object records.
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "commands.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/db/stored_hands.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::cli {

/// db::StoredHands that warns on stderr ("warning: ...").
class StoredHands : public db::StoredHands {
 public:
  explicit StoredHands(const db::GraspDatabase& d);
};

/// The object mesh of a stored grasp: `mesh_flag` when given, else the file the database
/// recorded, read in the unit it was stored in; InputError when it is missing or its
/// triangles are not the stored object's (hash differs).
geometry::MeshLoadResult load_stored_object(const Globals& g, const db::GraspDatabase& d,
                                            std::int64_t object_id, const std::string& mesh_flag);

}  // namespace pickplan::cli
