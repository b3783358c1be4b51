#pragma once
// One grasp evaluated and printed: `pickplan grasp eval` (a pose given) and `pickplan grasps
// eval` (a stored grasp) write the same output.
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "pickplan/grasp/evaluate.hpp"
#include "pickplan/grasp/robust.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::cli {

struct EvalRequest {
  const std::string& object;  ///< as the user named it (echoed)
  const geometry::MeshLoadResult& loaded;
  const hand::HandModel& hand;
  const hand::Pose& pose;  ///< TCP in the object frame
  const grasp::GraspEvalSettings& settings;
  const grasp::RobustSettings* robust = nullptr;  ///< also the robust ε when set
};

/// Evaluates, prints (JSON with --json, else a short table) and returns the exit code (0).
/// `extra` keys are added to the JSON object.
int print_evaluation(const Globals& g, const EvalRequest& request, const nlohmann::json& extra);

}  // namespace pickplan::cli
