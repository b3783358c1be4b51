#pragma once
// The CLI's subcommand groups. Each registers its subcommands and returns nothing; the
// chosen subcommand's callback stores its exit code in `exit_code`.
#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::cli {

struct Globals {
  bool json = false;
  int verbosity = 0;
  int exit_code = 0;
  /// When the process began (as the kernel records it): a command's --budget counts from here,
  /// so it covers starting the program and loading every input.
  Deadline::Clock::time_point start = Deadline::Clock::now();
  /// The whole command's deadline: `budget_s` from the process start.
  Deadline deadline(double budget_s) const { return Deadline(start, budget_s); }
  /// Seconds since the process began.
  double elapsed_s() const { return Deadline(start, 0).elapsed_s(); }
};

/// A progress line on stderr, shown only when stderr is a terminal and cleared when the
/// object goes away (however the step ends).
class ProgressLine {
 public:
  ProgressLine();
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  bool enabled() const { return enabled_; }
  /// Replaces the line's text (nothing when stderr is not a terminal).
  void show(const std::string& text);

 private:
  bool enabled_ = false, shown_ = false;
};

/// When this process began, on the steady clock (from /proc/self/stat; now when unreadable).
Deadline::Clock::time_point process_start_time();

void add_mesh_commands(CLI::App& app, Globals& g);
void add_robot_commands(CLI::App& app, Globals& g);
/// `robot acm` (collision module); call after add_robot_commands.
void add_robot_acm_command(CLI::App& app, Globals& g);
void add_hand_commands(CLI::App& app, Globals& g);
/// The help of a --hand option: the hands known by name (hand::hand_names), or a YAML file.
std::string hand_option_help();
void add_grasp_commands(CLI::App& app, Globals& g);
/// `grasps list|show|export` (the grasp database).
void add_grasps_commands(CLI::App& app, Globals& g);
/// The `grasps` group, created on first use: every `grasps` subcommand registers into it.
CLI::App* grasps_group(CLI::App& app);
/// Grasp database path: `flag` if given, else $PICKPLAN_DB, else "pickplan.db".
std::string default_db_path(const std::string& flag);
/// `pickplan grasps plan` (grasps_plan_command.cpp), with --db into the grasp database.
void add_grasps_plan_command(CLI::App& grasps, Globals& g);
/// `pickplan grasps eval` (grasps_eval_command.cpp): re-score a stored grasp.
void add_grasps_eval_command(CLI::App& grasps, Globals& g);

/// `pickplan db build|merge` (db_commands.cpp).
void add_db_commands(CLI::App& app, Globals& g);

/// `pickplan plan` and `pickplan bench motion` (motion_commands.cpp).
void add_motion_commands(CLI::App& app, Globals& g);

/// `pickplan sim grasp` (sim_commands.cpp).
void add_sim_commands(CLI::App& app, Globals& g);
/// `pickplan pick` (pick_commands.cpp).
void add_pick_commands(CLI::App& app, Globals& g);
/// `pickplan view` (view_command.cpp): the browser viewer.
void add_view_command(CLI::App& app, Globals& g);

/// A --pose flag: "x y z qx qy qz qw" (metres, unit quaternion). Throws InputError naming the
/// flag and what is wrong.
Eigen::Isometry3d parse_pose_flag(const std::string& text);

/// Accepts a decimal integer in lo ... hi only (CLI11 alone wraps "-1" to 2^64-1; no sign, no
/// exponent): the one validator behind every seed and id option.
CLI::Validator integer_in(std::uint64_t lo, std::uint64_t hi);
/// --seed: 0 ... 2^64-1.
extern const CLI::Validator kUnsignedInteger;
/// A grasp database id (--run, grasp ID): 1 ... 2^63-1.
extern const CLI::Validator kDatabaseId;
/// A finite number > 0 of `unit` (CLI::PositiveNumber lets NaN and inf through).
CLI::Validator finite_positive(const std::string& unit);
/// A budget: finite_positive("seconds").
extern const CLI::Validator kPositiveSeconds;

/// --package NAME=DIR (repeatable) on a command that loads a URDF.
void add_package_option(CLI::App* c, std::vector<std::string>& packages);
/// URDF load settings for --package values and $ROS_PACKAGE_PATH; InputError for a value
/// that is not NAME=DIR.
robot::UrdfLoadSettings urdf_settings(const std::vector<std::string>& packages);

/// After a CLI11 parse error: a one-line message naming the word of `args` (argv without the
/// program) that is not a command or option where it stands and the nearest valid one, or ""
/// when no word is to blame (CLI11's own message is then the clearer one).
std::string explain_usage_error(const CLI::App& app, const std::vector<std::string>& args);

/// Loads the object mesh a command works on, `unit` from its --unit flag, within the
/// command's `deadline` (BudgetExceeded when it ends first). Unless --json, warns on stderr
/// when the part's size is implausible, saying the unit it was read in and whether that was
/// guessed (the JSON output carries `size_warning`). When stderr is a terminal, a load that
/// takes longer than 0.5 s shows a progress line there.
geometry::MeshLoadResult load_object_mesh(const Globals& g, const std::string& path,
                                          const std::string& unit,
                                          const Deadline& deadline = Deadline());

/// A planned grasp read back from a grasps JSON file: its TCP pose in the object frame and the
/// hand's preshape.
struct GraspCase {
  long index = -1;  ///< position in the file
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::vector<double> preshape_q;
  nlohmann::json record;  ///< the grasp's whole object as the file holds it (ε, contacts, ...)
};
/// Grasps from `pickplan grasps plan --json` or `grasps show --json` output: an object with a
/// "grasps" array, an array, or one grasp object (each with "pose" and "preshape_q", the
/// latter of the hand's dof values); or, for a .h5/.hdf5 file, an ACRONYM-style HDF5 file
/// (db/acronym.hpp: its TCP poses, else its gripper frames moved to the hand's TCP, opened to
/// the hand's default preshape). `only`: just that index. InputError naming the file, the
/// grasp and what is wrong.
std::vector<GraspCase> read_grasp_cases(const std::string& path, std::optional<long> only,
                                        const hand::HandModel& hand);

/// Runs `body`, mapping pickplan::InputError to exit code 2 with a one-line message
/// (and {"error": ...} on stdout when --json).
int guarded(const Globals& g, const std::function<int()>& body);

}  // namespace pickplan::cli
