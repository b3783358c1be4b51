#include "pickplan/collision/acm.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
#include <set>

#include "pickplan/core/error.hpp"
#include "robot_data.hpp"

namespace pickplan::collision {
namespace {

// The generated matrix against the shipped SRDF's disabled pairs: the differences are
// printed (they are reported in docs/collision.md); the pairs FCL sees colliding in the
// samples must never be "Never".
TEST(Acm, PandaAgainstShippedSrdf) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto m = robot::load_urdf(testing::panda_dir() / "panda.urdf");
  const auto links = make_robot_bodies(m, {});
  AcmSettings s;
  const char* env = std::getenv("PICKPLAN_ACM_TEST_SAMPLES");
  s.samples = env && *env ? std::atoi(env) : 1000;
  s.seed = 1;
  const auto r = generate_acm(m, links, s);
  const auto again = generate_acm(m, links, s);
  ASSERT_EQ(r.disabled.size(), again.disabled.size());
  for (std::size_t i = 0; i < r.disabled.size(); ++i) {
    EXPECT_EQ(r.disabled[i].link_a, again.disabled[i].link_a);
    EXPECT_EQ(r.disabled[i].reason, again.disabled[i].reason);
  }
  std::set<std::pair<std::string, std::string>> ours, shipped;
  std::map<std::pair<std::string, std::string>, std::string> why;
  auto key = [](std::string a, std::string b) {
    if (b < a) std::swap(a, b);
    return std::make_pair(a, b);
  };
  int adjacent = 0;
  for (const auto& e : r.disabled) {
    ours.insert(key(m.links[e.link_a].name, m.links[e.link_b].name));
    why[key(m.links[e.link_a].name, m.links[e.link_b].name)] =
        std::string(to_string(e.reason)) + ", " + std::to_string(e.collisions) + " collisions";
    adjacent += e.reason == AcmReason::kAdjacent;
    EXPECT_TRUE(e.reason != AcmReason::kNever || e.collisions == 0);
  }
  EXPECT_EQ(adjacent, 10);
  for (const auto& [a, b] : testing::srdf_disabled_pairs(testing::panda_dir() / "panda.srdf"))
    shipped.insert(key(a, b));
  int only_ours = 0, only_shipped = 0;
  for (const auto& p : ours)
    if (!shipped.count(p)) {
      ++only_ours;
      std::printf("generated only: %s %s (%s)\n", p.first.c_str(), p.second.c_str(),
                  why[p].c_str());
    }
  for (const auto& p : shipped)
    if (!ours.count(p)) {
      ++only_shipped;
      std::printf("shipped only:   %s %s\n", p.first.c_str(), p.second.c_str());
    }
  std::printf(
      "%d samples in %.2f s: %zu disabled (shipped %zu), %d enabled; %d only generated, "
      "%d only shipped\n",
      r.samples, r.time_s, r.disabled.size(), shipped.size(), r.checked_pairs, only_ours,
      only_shipped);
  // Most of the shipped pairs are found; every adjacent pair is.
  EXPECT_GE(static_cast<int>(shipped.size()) - only_shipped, 25);
  const std::string srdf = acm_to_srdf(m, r);
  EXPECT_NE(srdf.find("<disable_collisions link1=\"panda_link0\" link2=\"panda_link1\" "
                      "reason=\"Adjacent\"/>"),
            std::string::npos);
  AcmSettings none;
  none.samples = 0;
  EXPECT_THROW(generate_acm(m, links, none), InputError);
}

}  // namespace
}  // namespace pickplan::collision
