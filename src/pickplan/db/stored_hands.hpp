#pragma once
// The hand a stored grasp was planned with, found again from the database's hand record.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pickplan/db/grasp_db.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::db {

/// The hand of a stored grasp: loaded from the hand file the database names when it still
/// exists, else the shipped hand of that name. `problem` says why there is no model (the file
/// is gone and no shipped hand has the name, or it does not load) or, with a model, that the
/// file changed since the grasps were stored (its hash differs).
struct StoredHand {
  std::optional<hand::HandModel> model;
  std::string problem;
};

/// Loads each hand of a database once (by hand id). Problems the caller can go on with are
/// passed to `warn` (the message without a "warning: " prefix), once per hand.
class StoredHands {
 public:
  explicit StoredHands(const GraspDatabase& d, std::function<void(const std::string&)> warn = {})
      : db_(d), warn_(std::move(warn)) {}
  const StoredHand& get(std::int64_t hand_id);
  /// The model, or InputError naming the hand, the problem and the fix (`what` says what it
  /// is needed for). A changed hand file is a warning.
  const hand::HandModel& require(std::int64_t hand_id, const std::string& what);
  /// The hand's link names by index (empty when the hand cannot be loaded; a warning then,
  /// or when its file changed).
  const std::vector<std::string>& link_names(std::int64_t hand_id);

 private:
  void warn(const std::string& message) const {
    if (warn_) warn_(message);
  }
  const GraspDatabase& db_;
  std::function<void(const std::string&)> warn_;
  std::map<std::int64_t, StoredHand> hands_;
  std::map<std::int64_t, std::vector<std::string>> links_;
};

}  // namespace pickplan::db
