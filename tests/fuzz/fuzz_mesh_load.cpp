// libFuzzer target for the mesh loaders and everything that runs on a loaded mesh.
// Byte 0 picks the format; the rest is the file. Any outcome but a mesh or an InputError
// (a crash, a sanitizer report, another exception, a hang) is a bug.
#include <cstddef>
#include <cstdint>
#include <span>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/repair.hpp"
#include "pickplan/geometry/validate.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pickplan::geometry;
  static const char* kFormats[] = {"stl", "obj", "off", "ply", "3mf", "dae", "gltf", "glb"};
  if (size < 1) return 0;
  const char* format = kFormats[data[0] % 8];
  const std::span<const std::uint8_t> bytes(data + 1, size - 1);
  try {
    MeshLoadSettings settings;
    settings.timeout_s = 1.0;  // assimp loops forever on some inputs: that must end as an error
    const auto r = load_mesh_from_memory(bytes, format, settings, "fuzz");
    const auto report = validate_mesh(r.mesh);
    if (r.mesh.num_triangles() < 20000) {
      const auto fixed = repair_mesh(r.mesh);
      (void)validate_mesh(fixed.mesh);
    }
    if (report.solid) (void)compute_mass_properties(r.mesh);
  } catch (const pickplan::InputError&) {
    // expected for malformed input
  }
  return 0;
}
