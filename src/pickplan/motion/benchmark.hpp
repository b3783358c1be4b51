#pragma once
// Motion benchmarks over MotionBenchMaker-style problem folders: every problem planned,
// simplified and time-parameterized, per-scene statistics, optionally beside a baseline
// planner run on the same problems in the same process.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "pickplan/collision/scene.hpp"
#include "pickplan/motion/planner.hpp"
#include "pickplan/motion/planning_robot.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::motion {

struct BenchProblem {
  std::string scene;                 ///< scene type (folder name without the robot suffix)
  std::string id;                    ///< "NNNN"
  std::filesystem::path scene_file;  ///< MoveIt PlanningScene YAML
  std::filesystem::path request_file;  ///< MoveIt MotionPlanRequest YAML
  bool for_robot = false;  ///< its folder is named `<scene>_<tag>`, robot_name starting with tag
};

/// Problems under `dir`: every `sceneNNNN.yaml` with a `requestNNNN.yaml` beside it, in
/// `dir` itself or one or two folder levels below (the MBM tarballs' `problems/<scene>_<robot>/`
/// layout). A folder named `<scene>_<tag>` whose tag begins `robot_name` ("box_ur5" for
/// "ur5_robotiq85") is for this robot and its scene type is `<scene>`; when some folders are
/// for this robot, only those are taken (a folder holding several robots' problems).
/// Sorted by scene, then id. Throws InputError when `dir` is not a folder or holds none.
std::vector<BenchProblem> find_bench_problems(const std::filesystem::path& dir,
                                              const std::string& robot_name);

struct BenchSettings {
  std::string planner = "rrtc";
  std::string baseline;  ///< e.g. "ompl:RRTConnect" (exact FCL checker); empty: none
  PlannerSettings plan;  ///< budget_s is per problem
  std::vector<int> active_joints;  ///< q indices that move (empty: all)
  double simplify_budget_s = 1.0;
  /// The sphere checker's obstacle grid cell (SphereCheckerSettings::grid_cell); 0: no grid
  /// (its build, per scene, costs more than it saves in one query).
  double sphere_grid_cell = 0;
  /// The planner on the exact FCL checker instead of the sphere checker (as the baseline).
  bool exact_checker = false;
  bool time_parameterize = true;
  /// Re-check every returned path with the exact checker at this Euclidean step (rad);
  /// 0: no re-check.
  double verify_resolution = 0;
  /// Also run the planner with certified edges (PlannerSettings::certify_edges, and the
  /// simplifier's) on the same problems: BenchReport::certified. plan.certify_edges itself
  /// applies to the main run.
  bool certify = false;
  std::size_t max_problems = 0;  ///< 0: all; else an even sample across the list
  std::function<void(std::size_t done, std::size_t total)> progress;
};

struct ProblemRecord {
  std::string scene, id;
  PlanStatus status = PlanStatus::kInvalidRequest;
  std::string message;
  double setup_s = 0;     ///< the checkers' scene setup
  double plan_s = 0;      ///< setup + the planner call: the planning time
  double simplify_s = 0;
  double time_param_s = 0;
  double length_before = 0, length_after = 0;
  double duration_s = 0;  ///< trajectory duration
  bool verified = true;   ///< the exact fine re-check found the path free (or none was run)
  std::size_t simplify_states = 0;  ///< states the simplifier checked
  PlanStats stats;
};

struct BenchSummary {
  std::size_t problems = 0, solved = 0, verify_failures = 0;
  double success_rate = 0;
  double median_planning_time_s = 0, p95_planning_time_s = 0, max_planning_time_s = 0;
  double median_setup_time_s = 0;  ///< the checkers' scene setup, part of the planning time
  double median_simplify_time_s = 0, median_total_time_s = 0;  ///< total: plan+simplify+TP
  double median_path_length_before = 0, median_path_length_after = 0;
};

struct BenchRun {
  std::string planner;
  std::vector<ProblemRecord> records;
  BenchSummary overall;
  std::map<std::string, BenchSummary> scenes;
};

struct BenchReport {
  BenchRun main, baseline;  ///< baseline.records empty when none was asked for
  BenchRun certified;       ///< BenchSettings::certify: the planner with certified edges
  std::string robot;
};

/// Runs the benchmark: per problem the sphere and exact checkers set to the scene (timed as
/// part of planning), the planner, its simplifier, time parameterization.
BenchReport run_motion_benchmark(const PlanningRobot& robot,
                                 const std::vector<BenchProblem>& problems,
                                 const BenchSettings& settings);

/// One run of the report as `pickplan bench motion --json` prints it (docs/motion.md): planner,
/// overall, scenes, and with `per_problem` problems[] (JSON text).
std::string to_json(const BenchRun& run, bool per_problem);

/// The whole report as `pickplan bench motion --json` prints it: the main run's keys, robot,
/// and with a baseline `baseline` and `speedup_median` (baseline median / main median), with
/// settings.certify `certified` (JSON text; the CLI adds the model and settings echoes).
std::string to_json(const BenchReport& report, const BenchSettings& settings, bool per_problem);

/// Summary statistics of a set of records.
BenchSummary summarize(const std::vector<const ProblemRecord*>& records);

}  // namespace pickplan::motion
