#include "pickplan/motion/ompl_log.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>

#include "pickplan/core/error.hpp"

namespace pickplan::motion {
namespace {

void write_planner(std::ostream& os, const BenchRun& run) {
  os << run.planner << "\n";
  os << "0 common properties\n";
  os << "8 properties for each run\n";
  os << "time REAL\nsolved BOOLEAN\nsimplification_time REAL\nraw_length REAL\nlength REAL\n"
        "trajectory_duration REAL\nscene VARCHAR(128)\nproblem VARCHAR(32)\n";
  os << run.records.size() << " runs\n";
  for (const auto& r : run.records) {
    const bool ok = r.status == PlanStatus::kSolved;
    os << r.plan_s << "; " << (ok ? 1 : 0) << "; ";
    if (ok)
      os << r.simplify_s << "; " << r.length_before << "; " << r.length_after << "; "
         << r.duration_s << "; ";
    else
      os << "nan; nan; nan; nan; ";
    os << r.scene << "; " << r.id << "; \n";
  }
  os << ".\n";
}

}  // namespace

void write_ompl_benchmark_log(const std::filesystem::path& path, const BenchReport& rep,
                              const BenchSettings& s) {
  std::ofstream os(path);
  if (!os) throw InputError(path.string() + ": cannot write the benchmark log");
  os.precision(9);
  char host[256] = "localhost";
  ::gethostname(host, sizeof(host) - 1);
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M:%S", std::gmtime(&now));
  double total = 0;
  for (const BenchRun* run : {&rep.main, &rep.baseline})
    for (const auto& r : run->records) total += r.plan_s + r.simplify_s + r.time_param_s;
  os << "pickplan version " << PICKPLAN_MOTION_VERSION << "\n";
  os << "Experiment " << rep.robot << "_motion\n";
  os << "Running on " << host << "\n";
  os << "Starting at " << date << "\n";
  os << "<<<|\nrobot " << rep.robot << ", " << rep.main.records.size()
     << " problems, edge resolution " << s.plan.resolution << " rad\n|>>>\n";
  os << "<<<|\n|>>>\n";
  os << s.plan.seed << " is the random seed\n";
  os << s.plan.budget_s << " seconds per run\n";
  os << "0 MB per run\n";
  os << rep.main.records.size() << " runs per planner\n";
  os << total << " seconds spent to collect the data\n";
  os << "0 enum types\n";
  const bool baseline = !rep.baseline.records.empty();
  os << (baseline ? 2 : 1) << " planners\n";
  write_planner(os, rep.main);
  if (baseline) write_planner(os, rep.baseline);
  if (!os) throw InputError(path.string() + ": writing the benchmark log failed");
}

}  // namespace pickplan::motion
