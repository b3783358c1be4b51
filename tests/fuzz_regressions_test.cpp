// Inputs the fuzzer found (tests/fuzz/regressions/: byte 0 = format index, as in
// fuzz_mesh_load.cpp). Each must end as a mesh or an InputError, within the load budget.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/repair.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::geometry {
namespace {

namespace fs = std::filesystem;

TEST(FuzzRegressions, EveryFoundInputEndsCleanly) {
  static const char* kFormats[] = {"stl", "obj", "off", "ply", "3mf", "dae", "gltf", "glb"};
  const fs::path dir = fs::path(PICKPLAN_SOURCE_DIR) / "tests/fuzz/regressions";
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    SCOPED_TRACE(e.path().filename().string());
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> data((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
    ASSERT_FALSE(data.empty());
    ++n;
    MeshLoadSettings settings;
    settings.timeout_s = 2.0;
    Stopwatch clock;
    try {
      const auto r = load_mesh_from_memory({data.data() + 1, data.size() - 1},
                                           kFormats[data[0] % 8], settings, "fuzz-input");
      (void)validate_mesh(repair_mesh(r.mesh).mesh);
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find("fuzz-input"), std::string::npos) << err.what();
    }
    EXPECT_LT(clock.seconds(), 5.0);
  }
  EXPECT_GE(n, 4);
}

}  // namespace
}  // namespace pickplan::geometry
