#pragma once
// Planner settings for tests: a seed, a bound on candidates, every candidate recorded.
#include <cstdint>

#include "pickplan/grasp/generator.hpp"

namespace pickplan::grasp::testing {

inline PlanSettings bounded(std::uint64_t seed, long max_candidates, long n = 1000000,
                            double budget_s = 30) {
  PlanSettings s;
  s.n = n;
  s.budget_s = budget_s;
  s.seed = seed;
  s.max_candidates = max_candidates;
  s.record_candidates = true;
  return s;
}

}  // namespace pickplan::grasp::testing
