// The registry of candidate generators: name → factory. The built-in generators are the table
// below, one line each; register_generator adds more at run time (tests, applications).
#include <mutex>

#include "pickplan/core/error.hpp"
#include "pickplan/core/suggest.hpp"
#include "pickplan/grasp/detail/generators.hpp"
#include "pickplan/grasp/generator.hpp"

namespace pickplan::grasp {

namespace {

struct Entry {
  std::string name;
  GeneratorFactory make;
};

struct Registry {
  std::mutex mutex;
  std::vector<Entry> entries{
      {"surface-normal", detail::surface_normal_factory()},
      {"antipodal", detail::antipodal_factory()},
      {"primitives", detail::primitives_factory()},
      {"medial", detail::medial_factory()},
      {"medial-grid", detail::medial_grid_factory()},
  };
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void register_generator(const std::string& name, GeneratorFactory factory) {
  if (name.empty()) throw InputError("register_generator: the name is empty");
  if (!factory) throw InputError("register_generator('" + name + "'): no factory");
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  for (const auto& e : r.entries) {
    if (e.name == name) throw InputError("planner '" + name + "' is already registered");
  }
  r.entries.push_back({name, std::move(factory)});
}

std::vector<std::string> generator_names() {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  std::vector<std::string> out;
  out.reserve(r.entries.size());
  for (const auto& e : r.entries) out.push_back(e.name);
  return out;
}

std::unique_ptr<CandidateGenerator> make_generator(const std::string& name,
                                                   const std::any& settings) {
  GeneratorFactory make;
  {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    for (const auto& e : r.entries) {
      if (e.name == name) make = e.make;
    }
  }
  if (!make) {
    const auto names = generator_names();
    throw InputError("unknown planner '" + name + "'" + did_you_mean(name, names) +
                     " (known: " + join_names(names) + ")");
  }
  auto gen = make(settings);
  if (gen == nullptr) {
    throw InputError("planner '" + name + "': the settings given are not of its settings type");
  }
  return gen;
}

std::unique_ptr<CandidateGenerator> make_generator(const std::string& name) {
  return make_generator(name, std::any());
}

}  // namespace pickplan::grasp
