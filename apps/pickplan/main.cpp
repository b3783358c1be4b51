// pickplan — plans robot picks from CAD models. Flags -> Settings -> library call.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <time.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/log.hpp"

namespace pickplan::cli {

CLI::Validator integer_in(std::uint64_t lo, std::uint64_t hi) {
  const std::string range = std::to_string(lo) + " ... " +
                            (hi == UINT64_MAX ? std::string("2^64-1") : std::to_string(hi));
  return CLI::Validator(
      [lo, hi, range](std::string& v) -> std::string {
        std::uint64_t x = 0;
        const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
        if (v.empty() || ec != std::errc() || end != v.data() + v.size() || x < lo || x > hi)
          return "'" + v + "' must be an integer in " + range;
        return {};
      },
      "INT in " + range);
}

const CLI::Validator kUnsignedInteger = integer_in(0, UINT64_MAX);
const CLI::Validator kDatabaseId = integer_in(1, INT64_MAX);
CLI::Validator finite_positive(const std::string& unit) {
  return CLI::Validator(
      [unit](std::string& v) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !std::isfinite(x) || !(x > 0))
          return "'" + v + "' must be a finite number of " + unit + " > 0";
        return {};
      },
      "NUMBER > 0");
}

const CLI::Validator kPositiveSeconds = finite_positive("seconds");

Eigen::Isometry3d parse_pose_flag(const std::string& text) {
  std::istringstream in(text);
  double v[7];
  for (double& x : v) {
    if (!(in >> x) || !std::isfinite(x)) {
      throw InputError("--pose '" + text + "': expected 7 finite numbers \"x y z qx qy qz qw\"");
    }
  }
  std::string extra;
  if (in >> extra) throw InputError("--pose '" + text + "': more than 7 numbers");
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    throw InputError("--pose '" + text + "': the quaternion (qx qy qz qw) is not unit length");
  }
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return p;
}

ProgressLine::ProgressLine() : enabled_(::isatty(STDERR_FILENO) != 0) {}

ProgressLine::~ProgressLine() {
  if (shown_) std::fprintf(stderr, "\r\033[K");
}

void ProgressLine::show(const std::string& text) {
  if (!enabled_) return;
  std::fprintf(stderr, "\r\033[K%s", text.c_str());
  std::fflush(stderr);
  shown_ = true;
}

Deadline::Clock::time_point process_start_time() {
  const auto now = Deadline::Clock::now();
  std::ifstream f("/proc/self/stat");
  std::string stat;
  std::getline(f, stat);
  const auto close = stat.rfind(')');  // the command name may hold spaces and parentheses
  timespec boot{};
  if (close == std::string::npos || ::clock_gettime(CLOCK_BOOTTIME, &boot) != 0) return now;
  std::istringstream fields(stat.substr(close + 1));
  std::string field;
  for (int i = 3; i <= 22 && fields >> field; ++i) {  // field 22: starttime, in clock ticks
    if (i < 22) continue;
    const double started = std::strtod(field.c_str(), nullptr) /
                           static_cast<double>(::sysconf(_SC_CLK_TCK));
    const double age = static_cast<double>(boot.tv_sec) + 1e-9 * boot.tv_nsec - started;
    if (!(age >= 0 && age < 60)) return now;  // not plausible: count from now
    return now - std::chrono::duration_cast<Deadline::Clock::duration>(
                     std::chrono::duration<double>(age));
  }
  return now;
}

int guarded(const Globals& g, const std::function<int()>& body) {
  try {
    return body();
  } catch (const BudgetExceeded& e) {
    // The budget ended before there was any result to report (e.g. while loading).
    if (g.json) {
      std::cout << nlohmann::json{{"status", "timeout"}, {"message", e.what()},
                                  {"time_s", g.elapsed_s()}}
                       .dump(2)
                << "\n";
    }
    std::cerr << "timeout: " << e.what() << "\n";
    return 1;
  } catch (const InputError& e) {
    if (g.json) std::cout << nlohmann::json{{"error", e.what()}}.dump(2) << "\n";
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    if (g.json) std::cout << nlohmann::json{{"error", e.what()}}.dump(2) << "\n";
    std::cerr << "internal error: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace pickplan::cli

int main(int argc, char** argv) {
  using namespace pickplan;
  const auto started = cli::process_start_time();
  CLI::App app{"pickplan " PICKPLAN_VERSION
               " — plans robot picks from CAD models: meshes, hands, grasps, motion, "
               "simulation."};
  app.set_version_flag("--version", std::string("pickplan ") + PICKPLAN_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  pickplan mesh info data/objects/bracket.stl\n"
      "  pickplan mesh info part.stl --unit mm --json\n"
      "  pickplan mesh repair broken.stl fixed.stl\n"
      "  pickplan robot check panda.urdf --json\n"
      "  pickplan hand info franka_hand --json\n"
      "  pickplan grasps list --db grasps.db --fc\n"
      "  pickplan grasps plan part.stl --hand franka_hand --planner medial-grid --json\n"
      "  pickplan grasps plan part.stl --hand franka_hand --planner antipodal --db grasps.db\n"
      "  pickplan grasps eval --db grasps.db --id 1 --json\n"
      "  pickplan grasps export --db grasps.db --object part --out part_grasps.json\n"
      "  pickplan grasps export --db grasps.db --object part --format acronym --out part.h5\n"
      "  pickplan db build --manifest parts.txt --hand franka_hand --planner antipodal \\\n"
      "      --shard 0/4 --db shard0.db\n"
      "  pickplan plan --robot panda.urdf --srdf panda.srdf --scene s.yaml --request r.yaml\n"
      "  pickplan sim grasp part.stl --hand franka_hand --grasps grasps.json --json\n"
      "  pickplan pick data/scenarios/panda_table_pick.yaml --json --out plan.json\n"
      "  pickplan view part.stl --grasps grasps.json --robot panda.urdf --scene s.yaml\n"
      "data/ is the source folder's, or PREFIX/share/pickplan after `cmake --install`.\n"
      "Run `pickplan COMMAND --help` for a command's options.\n"
      "Exit codes: 0 ok, 1 no result, 2 bad input or usage (a mistyped command or option\n"
      "is named, with the nearest valid one).");
  cli::Globals g;
  g.start = started;
  app.add_flag("-v,--verbose", g.verbosity, "more log output on stderr (-vv for debug)");
  cli::add_mesh_commands(app, g);
  cli::add_robot_commands(app, g);
  cli::add_robot_acm_command(app, g);
  cli::add_hand_commands(app, g);
  cli::add_grasp_commands(app, g);
  cli::add_grasps_commands(app, g);
  cli::add_grasps_plan_command(*cli::grasps_group(app), g);
  cli::add_grasps_eval_command(*cli::grasps_group(app), g);
  cli::add_db_commands(app, g);
  cli::add_motion_commands(app, g);
  cli::add_sim_commands(app, g);
  cli::add_pick_commands(app, g);
  cli::add_view_command(app, g);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    const std::vector<std::string> args(argv + 1, argv + argc);
    std::string why = cli::explain_usage_error(app, args);
    if (why.empty()) {
      app.exit(e);  // CLI11's message and the usage hint on stderr
      why = e.what();
    } else {
      std::cerr << "error: " << why << "\n";
    }
    // With --json anywhere on the line, the error is also JSON on stdout.
    if (std::find(args.begin(), args.end(), "--json") != args.end())
      std::cout << nlohmann::json{{"error", why}}.dump(2) << "\n";
    return 2;
  }
  return g.exit_code;
}
