#pragma once
// Internal to the pipeline module: the physics simulation of a scenario cell, shared by the
// pick (pick.cpp) and the replay of a pick plan (pick_replay.cpp).
#include <memory>

#include "pickplan/pipeline/scenario.hpp"
#include "pickplan/sim/pick_sim.hpp"

namespace pickplan::pipeline::detail {

/// The physics simulation of a cell: the part (decomposed within `decomposition_budget_s`, or
/// read from the disk cache) with the scenario's arm, hand and fixtures.
std::unique_ptr<sim::PickSimulator> make_simulator(const Scenario& s, const ScenarioPart& part,
                                                   const robot::RobotModel& arm,
                                                   const hand::HandModel& hand,
                                                   const geometry::TriangleMesh& mesh,
                                                   double decomposition_budget_s);

}  // namespace pickplan::pipeline::detail
