#pragma once
// The MotionBenchMaker problems of ../shared/data/motion/mbm, extracted once per test
// process into a temporary folder (removed at exit).
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "pickplan/collision/mbm.hpp"
#include "test_support.hpp"

namespace pickplan::collision::testing {

struct MbmProblem {
  std::string scene_name;  ///< e.g. "box_panda"
  std::filesystem::path scene, request;
};

class MbmData {
 public:
  /// The Panda scenes, parsed once per process (same order as problems("panda")).
  static const std::vector<Scene>& panda_scenes() {
    static const std::vector<Scene> scenes = [] {
      std::vector<Scene> v;
      for (const auto& p : problems("panda")) v.push_back(load_planning_scene(p.scene));
      return v;
    }();
    return scenes;
  }

  /// Problems of `robot` ("panda" or "ur5"), sorted by scene and number. Empty on failure.
  static const std::vector<MbmProblem>& problems(const std::string& robot) {
    static MbmData panda("panda"), ur5("ur5");
    return robot == "panda" ? panda.problems_ : ur5.problems_;
  }

 private:
  explicit MbmData(const std::string& robot) {
    const auto tarball =
        ::pickplan::testing::shared_data() / "motion/mbm" / (robot + "_problems.tar.bz2");
    if (!std::filesystem::exists(tarball)) return;
    dir_ = std::filesystem::temp_directory_path() /
           ("pickplan-mbm-" + robot + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    const std::string cmd = "tar -xjf '" + tarball.string() + "' -C '" + dir_.string() + "'";
    if (std::system(cmd.c_str()) != 0) return;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir_)) {
      const std::string f = e.path().filename().string();
      if (f.rfind("scene", 0) != 0 || e.path().extension() != ".yaml") continue;
      MbmProblem p;
      p.scene_name = e.path().parent_path().filename().string();
      p.scene = e.path();
      p.request = e.path().parent_path() / ("request" + f.substr(5));
      problems_.push_back(p);
    }
    std::sort(problems_.begin(), problems_.end(),
              [](const MbmProblem& a, const MbmProblem& b) { return a.scene < b.scene; });
  }
  ~MbmData() {
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }
  std::filesystem::path dir_;
  std::vector<MbmProblem> problems_;
};

}  // namespace pickplan::collision::testing
