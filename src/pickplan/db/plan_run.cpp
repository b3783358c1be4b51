#include "pickplan/db/plan_run.hpp"

#include <nlohmann/json.hpp>

namespace pickplan::db {

std::string plan_run_settings(int n, double budget_s, const std::string& preshape,
                              const std::string& generator_settings) {
  return nlohmann::json{{"n", n},
                        {"budget_s", budget_s},
                        {"preshape", preshape},
                        {"generator", nlohmann::json::parse(generator_settings)}}
      .dump();
}

BeginRunResult begin_plan_run(GraspDatabase& db, const ObjectRecord& object,
                              const hand::HandModel& hand, const std::string& planner,
                              const std::string& run_settings, std::uint64_t seed) {
  RunRequest req;
  req.object_id = db.upsert_object(object);
  req.hand_id = db.upsert_hand(make_hand_record(hand));
  req.planner = planner;
  req.settings_json = run_settings;
  req.seed = seed;
  return db.begin_run(req);
}

const char* to_string(RunState state) {
  switch (state) {
    case RunState::kNew:
      return "new";
    case RunState::kResumed:
      return "resumed";
    case RunState::kFinished:
      return "finished";
  }
  return "new";
}

}  // namespace pickplan::db
