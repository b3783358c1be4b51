// `pickplan robot acm`: self-collision matrix generation, printed as SRDF.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "pickplan/collision/acm.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::cli {
namespace {

struct AcmOptions {
  std::string urdf;
  int samples = 10000;
  std::uint64_t seed = 0;
};

int run_acm(const AcmOptions& o) {
  if (o.samples < 1)
    throw InputError("--samples " + std::to_string(o.samples) + ": give at least 1 sample");
  const auto model = robot::load_urdf(o.urdf);
  const auto links = collision::make_robot_bodies(model, {});
  collision::AcmSettings s;
  s.samples = o.samples;
  s.seed = o.seed;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  if (tty)
    s.progress = [](int done, int total) {
      std::fprintf(stderr, "\rsampling %d/%d", done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
  const auto r = collision::generate_acm(model, links, s);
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
  acm->add_option("--samples", opts->samples, "random configurations to check (default 10000)");
  acm->add_option("--seed", opts->seed, "random seed (default 0); same seed, same output")
      ->check(kUnsignedInteger);
  acm->footer(
      "Example:\n  pickplan robot acm panda.urdf --samples 10000 --seed 0 > panda_acm.srdf\n"
      "Pairs: Adjacent (joined by a joint), Default (colliding at the zero configuration),\n"
      "Always (>= 95 % of samples), Never (no sample). Exact FCL checks on the collision\n"
      "meshes. A progress line goes to stderr when it is a terminal. Exit 2 on bad input.");
  acm->callback([&g, opts] { g.exit_code = guarded(g, [&] { return run_acm(*opts); }); });
}

}  // namespace pickplan::cli
