#pragma once
// OMPL's benchmark log format (what ompl::tools::Benchmark writes): read by
// ompl_benchmark_statistics (Debian ompl-demos) into the SQLite database Planner Arena opens.
#include <filesystem>

#include "pickplan/motion/benchmark.hpp"

namespace pickplan::motion {

/// One experiment (the robot and problem set), one planner entry per benchmarked planner
/// (the planner and, when run, the baseline), one run per problem with the properties
/// time, solved, simplification_time, raw_length, length, trajectory_duration, scene and
/// problem. Throws InputError when the file cannot be written.
void write_ompl_benchmark_log(const std::filesystem::path& path, const BenchReport& report,
                              const BenchSettings& settings);

}  // namespace pickplan::motion
