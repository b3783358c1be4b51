#pragma once
// Factories of the registered generators (generator.cpp's registry uses them).
#include <memory>

#include "pickplan/grasp/generator.hpp"

namespace pickplan::grasp::detail {

std::unique_ptr<CandidateGenerator> make_surface_normal();
std::unique_ptr<CandidateGenerator> make_antipodal();
std::unique_ptr<CandidateGenerator> make_medial();
std::unique_ptr<CandidateGenerator> make_medial_grid();

}  // namespace pickplan::grasp::detail
