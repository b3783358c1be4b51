// `pickplan robot acm`: self-collision matrix generation, printed as SRDF.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>

#include "commands.hpp"
#include "pickplan/collision/acm.hpp"
#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::cli {
namespace {

struct AcmOptions {
  std::string urdf;
  int samples = 10000;
  std::uint64_t seed = 0;
  double budget = std::numeric_limits<double>::infinity();
  std::vector<std::string> packages;
};

int run_acm(const Globals& g, const AcmOptions& o) {
  const Deadline deadline = g.deadline(o.budget);  // the whole command, loading included
  if (o.samples < 1 || o.samples > collision::kMaxAcmSamples)
    throw InputError("--samples " + std::to_string(o.samples) + ": give 1 ... " +
                     std::to_string(collision::kMaxAcmSamples) +
                     " samples (the matrix settles within 100000; --budget bounds the time)");
  if (!(o.budget > 0)) throw InputError("--budget: give a positive number of seconds");
  const auto model = robot::load_urdf(o.urdf, urdf_settings(o.packages));
  collision::check_acm_size(model);
  const auto links = collision::make_robot_bodies(model, {});
  collision::AcmSettings s;
  s.samples = o.samples;
  s.seed = o.seed;
  // A spent budget still samples nothing rather than meaning "no limit" (Deadline(<= 0)).
  s.budget_s = std::max(deadline.remaining_s(), 1e-9);
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  if (tty)
    s.progress = [](int done, int total) {
      std::fprintf(stderr, "\rsampling %d/%d", done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
  const auto r = collision::generate_acm(model, links, s);
  if (r.budget_exhausted) {
    std::cerr << (tty ? "\n" : "") << "warning: --budget " << o.budget << " s ran out after "
              << r.samples << " of " << r.requested_samples
              << " samples; pairs are classified on those (raise --budget for more)\n";
  }
  std::cout << collision::acm_to_srdf(model, r);
  return 0;
}

}  // namespace

void add_robot_acm_command(CLI::App& app, Globals& g) {
  auto* robot = app.get_subcommand("robot");
  auto opts = std::make_shared<AcmOptions>();
  auto* acm = robot->add_subcommand(
      "acm", "self-collision matrix: sample configurations, print SRDF disable_collisions");
  acm->add_option("URDF", opts->urdf, "robot description (.urdf)")->required();
  acm->add_option("--samples", opts->samples,
                  "random configurations to check (default 10000, at most 1000000)");
  acm->add_option("--seed", opts->seed, "random seed (default 0); same seed, same output")
      ->check(kUnsignedInteger);
  acm->add_option("--budget", opts->budget,
                  "wall-clock seconds from the start of the command, loading included "
                  "(default: none); sampling stops when it runs out and the output says how "
                  "many samples were done");
  add_package_option(acm, opts->packages);
  acm->footer(
      "Example:\n  pickplan robot acm panda.urdf --samples 10000 --seed 0 > panda_acm.srdf\n"
      "Pairs: Adjacent (joined by a joint), Default (colliding at the zero configuration),\n"
      "Always (>= 95 % of samples), Never (no sample). Exact FCL checks on the collision\n"
      "meshes; at most 500 links with collision geometry. A progress line goes to stderr\n"
      "when it is a terminal. Exit 2 on bad input.");
  acm->callback([&g, opts] { g.exit_code = guarded(g, [&] { return run_acm(g, *opts); }); });
}

}  // namespace pickplan::cli
