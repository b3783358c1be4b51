#include "pickplan/db/stored_hands.hpp"

#include <filesystem>

#include "pickplan/core/error.hpp"

namespace pickplan::db {

namespace fs = std::filesystem;

const StoredHand& StoredHands::get(std::int64_t hand_id) {
  auto it = hands_.find(hand_id);
  if (it != hands_.end()) return it->second;
  StoredHand s;
  const auto rec = db_.hand(hand_id);
  if (!rec) {
    s.problem = "hand id " + std::to_string(hand_id) + " is not in " + db_.path().string();
    return hands_.emplace(hand_id, std::move(s)).first->second;
  }
  std::error_code ec;
  const bool file_there = !rec->file_path.empty() && fs::is_regular_file(rec->file_path, ec);
  try {
    s.model = file_there ? hand::load_hand(rec->file_path) : hand::load_hand_by_name(rec->name);
    if (make_hand_record(*s.model).file_hash != rec->file_hash) {
      s.problem = "hand '" + rec->name + "': its file " + s.model->yaml.string() +
                  " changed since the grasps were stored (its hash differs); using it as it is now";
    }
  } catch (const InputError& e) {
    s.model.reset();
    s.problem = "hand '" + rec->name + "' of the stored grasps: " +
                (file_there || rec->file_path.empty()
                     ? std::string(e.what())
                     : "its file " + rec->file_path + " is gone and " + e.what());
  }
  return hands_.emplace(hand_id, std::move(s)).first->second;
}

const hand::HandModel& StoredHands::require(std::int64_t hand_id, const std::string& what) {
  const bool first = !hands_.contains(hand_id);
  const StoredHand& s = get(hand_id);
  if (!s.model) {
    throw InputError(s.problem + "; " + what +
                     " needs the hand file: restore it, or set PICKPLAN_DATA to the data folder "
                     "that holds the shipped hands");
  }
  if (first && !s.problem.empty()) warn(s.problem);
  return *s.model;
}

const std::vector<std::string>& StoredHands::link_names(std::int64_t hand_id) {
  auto it = links_.find(hand_id);
  if (it != links_.end()) return it->second;
  const StoredHand& s = get(hand_id);
  if (!s.problem.empty()) warn(s.problem + (s.model ? "" : "; contact links are null (not known)"));
  std::vector<std::string> names;
  if (s.model) {
    for (const auto& l : s.model->kinematics.links) names.push_back(l.name);
  }
  return links_.emplace(hand_id, std::move(names)).first->second;
}

}  // namespace pickplan::db
