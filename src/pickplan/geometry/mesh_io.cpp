#include "pickplan/geometry/mesh_io.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "pickplan/core/deadline.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/geometry/detail/readers.hpp"

namespace pickplan::geometry {
namespace {

std::string lower(std::string s) {
  for (auto& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

std::string extension_of(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  if (!e.empty() && e[0] == '.') e.erase(0, 1);
  return lower(e);
}

struct PositionKey {
  std::uint64_t x, y, z;
  bool operator==(const PositionKey&) const = default;
};
struct PositionHash {
  std::size_t operator()(const PositionKey& k) const {
    std::uint64_t h = k.x * 0x9e3779b97f4a7c15ULL;
    h ^= k.y + 0x7f4a7c159e3779b9ULL + (h << 6) + (h >> 2);
    h ^= k.z * 0xc2b2ae3d27d4eb4fULL + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

std::uint64_t bits(double d) { return std::bit_cast<std::uint64_t>(d == 0.0 ? 0.0 : d); }

// Merges vertices with bit-identical coordinates (after folding -0 into +0) and drops
// vertices no triangle uses. Non-finite vertices are kept apart (NaN != NaN). The first of
// identical points is kept, in the order of the file. An open-addressing table of indices
// into the kept points (no allocation per point).
std::size_t merge_identical(detail::RawMesh& raw) {
  const std::size_t n = raw.vertices.size();
  std::vector<std::uint32_t> remap(n, UINT32_MAX);
  std::vector<char> used(n, 0);
  for (const auto& t : raw.triangles) {
    for (auto i : t) used[i] = 1;
  }
  std::size_t referenced = 0;
  for (std::size_t i = 0; i < n; ++i) referenced += used[i];
  const std::size_t slots = std::bit_ceil(std::max<std::size_t>(16, 2 * referenced));
  constexpr std::uint32_t kEmpty = UINT32_MAX;
  std::vector<std::uint32_t> table(slots, kEmpty);
  const PositionHash hash;
  std::vector<Vec3> out;
  out.reserve(referenced);
  for (std::size_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    const Vec3& p = raw.vertices[i];
    if (!p.allFinite()) {
      remap[i] = static_cast<std::uint32_t>(out.size());
      out.push_back(p);
      continue;
    }
    const PositionKey key{bits(p.x()), bits(p.y()), bits(p.z())};
    for (std::size_t h = hash(key) & (slots - 1);; h = (h + 1) & (slots - 1)) {
      const std::uint32_t k = table[h];
      if (k == kEmpty) {
        table[h] = static_cast<std::uint32_t>(out.size());
        remap[i] = table[h];
        out.push_back(p);
        break;
      }
      const Vec3& q = out[k];
      if (PositionKey{bits(q.x()), bits(q.y()), bits(q.z())} == key) {
        remap[i] = k;
        break;
      }
    }
  }
  for (auto& t : raw.triangles) {
    for (auto& i : t) i = remap[i];
  }
  raw.vertices = std::move(out);
  return referenced - raw.vertices.size();
}

std::string fmt_extent(const Aabb& b) {
  const Vec3 e = b.extent();
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%.4g x %.4g x %.4g", e.x(), e.y(), e.z());
  return buf;
}

// Largest extents (m) of the objects a hand picks; beyond them the unit is probably wrong.
constexpr double kMinPlausibleExtent = 0.003;
constexpr double kMaxPlausibleExtent = 2.5;

constexpr LengthUnit kSuggestableUnits[] = {LengthUnit::kMetre, LengthUnit::kCentimetre,
                                            LengthUnit::kMillimetre, LengthUnit::kInch};

// The unit that would make the part `extent_m` (read in `read_as`) between 1 cm and 1 m
// across, nearest 10 cm; kAuto when none does.
LengthUnit plausible_unit(double extent_m, LengthUnit read_as) {
  LengthUnit best = LengthUnit::kAuto;
  double best_d = 1e300;
  for (LengthUnit u : kSuggestableUnits) {
    if (u == read_as) continue;
    const double e = extent_m * metres_per_unit(u) / metres_per_unit(read_as);
    const double d = std::abs(std::log10(e / 0.1));
    if (e >= 0.01 && e <= 1.0 && d < best_d) {
      best = u;
      best_d = d;
    }
  }
  return best;
}

// A warning when the part's largest extent is outside what a hand picks: the unit is then
// probably wrong (millimetres read as metres, or the reverse). Empty when plausible.
std::string size_warning(const MeshLoadResult& r, double extent_m, double custom_scale,
                         const std::string& nm) {
  if (!(extent_m > 0) || !std::isfinite(extent_m)) return {};
  if (extent_m >= kMinPlausibleExtent && extent_m <= kMaxPlausibleExtent) return {};
  char e[64];
  std::snprintf(e, sizeof(e), "%.4g m", extent_m);
  std::string w = nm + ": the part is " + e + " across, " +
                  (extent_m > kMaxPlausibleExtent ? "larger" : "smaller") +
                  " than any object a hand picks (3 mm to 2.5 m); read in " +
                  std::string(custom_scale > 0 ? r.unit_declared : to_string(r.unit_assumed)) +
                  (r.unit_guessed            ? " (guessed)"
                   : r.unit_declared.empty() ? " (given)"
                                             : " (declared by the file)");
  const LengthUnit u =
      custom_scale > 0 ? LengthUnit::kAuto : plausible_unit(extent_m, r.unit_assumed);
  if (u != LengthUnit::kAuto) {
    std::snprintf(e, sizeof(e), "%.4g m",
                  extent_m * metres_per_unit(u) / metres_per_unit(r.unit_assumed));
    w += "; if the file is in " + std::string(to_string(u)) + ", pass --unit " +
         std::string(to_string(u)) + " (" + e + " across)";
  } else {
    w += "; check the file's unit";
  }
  return w;
}

MeshLoadResult finish(detail::RawMesh raw, const MeshLoadSettings& settings, std::string_view name,
                      const Stopwatch& clock) {
  const std::string nm(name);
  MeshLoadResult r;
  r.format = raw.format;
  r.file_vertices = raw.vertices.size();
  r.file_triangles = raw.triangles.size();
  r.ignored_primitives = raw.ignored_primitives;
  for (auto& w : raw.warnings) r.warnings.push_back(nm + ": " + w);
  if (raw.triangles.empty()) {
    throw InputError(nm + ": the file holds no triangles" +
                     (raw.ignored_primitives > 0 ? " (only points or lines)" : std::string()));
  }
  if (raw.vertices.size() >= UINT32_MAX) throw InputError(nm + ": more than 4 billion vertices");
  const std::size_t merged = merge_identical(raw);
  r.merged_vertices = merged;
  if (raw.indexed && merged > 0) {
    r.warnings.push_back(nm + ": " + std::to_string(merged) +
                         " vertices had exactly the same coordinates as another and were merged");
  }
  Aabb box;
  for (const auto& v : raw.vertices) {
    if (v.allFinite()) box.extend(v);
  }
  const double diag = box.diagonal();

  LengthUnit unit = settings.unit;
  double scale = 0;  // metres per file unit when the file declares a unit LengthUnit lacks
  r.unit_declared = raw.unit_declared;
  if (raw.unit_metres > 0) {  // the file's own unit wins, also over an explicit one
    if (unit != LengthUnit::kAuto &&
        std::abs(metres_per_unit(unit) - raw.unit_metres) > 1e-9 * raw.unit_metres) {
      r.warnings.push_back(nm + ": the file declares " + raw.unit_declared + "; the unit " +
                           std::string(to_string(unit)) +
                           " given for files without one does not apply to it");
    }
    unit = LengthUnit::kMetre;
    scale = raw.unit_metres;
    for (LengthUnit u : {LengthUnit::kMetre, LengthUnit::kCentimetre, LengthUnit::kMillimetre,
                         LengthUnit::kMicron, LengthUnit::kInch, LengthUnit::kFoot}) {
      if (std::abs(metres_per_unit(u) - raw.unit_metres) <= 1e-9 * raw.unit_metres) {
        unit = u;
        scale = 0;
      }
    }
    if (scale > 0) {
      char f[32];
      std::snprintf(f, sizeof(f), "%.9g", scale);
      r.warnings.push_back(nm + ": " + raw.unit_declared + " is " + f +
                           " m per unit, none of m, cm, mm, um, in, ft: coordinates were "
                           "scaled to metres");
    }
  } else if (unit == LengthUnit::kAuto) {
    const bool mm_format = raw.format.rfind("stl", 0) == 0 || raw.format == "3mf";
    if (!raw.unit_declared.empty()) {
      throw InputError(nm + ": " + raw.unit_declared +
                       " is not a valid unit (3MF: micron, millimeter, centimeter, inch, foot, "
                       "meter; COLLADA: meter > 0); fix the file or pass --unit m|cm|mm|um|in|ft");
    } else if (mm_format) {
      unit = diag < 0.5 ? LengthUnit::kMetre : LengthUnit::kMillimetre;
      r.unit_guessed = true;
      r.unit_note = (nm + ": no unit given; assumed " +
                     (unit == LengthUnit::kMillimetre
                          ? std::string("millimetres (usual for ") +
                                (raw.format == "3mf" ? "3MF" : "STL") + ")"
                          : std::string("metres (the part would be under 0.5 mm)")) +
                     ", extent " + fmt_extent(box) + " units; pass --unit m|mm|cm to set it");
    } else {
      unit = diag > 3.0 ? LengthUnit::kMillimetre : LengthUnit::kMetre;
      r.unit_guessed = true;
      r.unit_note =
          (nm + ": ." + raw.format + " has no unit; assumed " +
           (unit == LengthUnit::kMillimetre ? "millimetres" : "metres") + " from the extent " +
           fmt_extent(box) + " units; pass --unit m|mm|cm to set it");
    }
  }
  r.unit_assumed = unit;
  const double s = scale > 0 ? scale : metres_per_unit(unit);
  if (s != 1.0) {
    for (auto& v : raw.vertices) v *= s;
  }
  r.mesh = TriangleMesh(std::move(raw.vertices), std::move(raw.triangles));
  r.size_warning = size_warning(r, box.extent().maxCoeff() * s, scale, nm);
  r.load_time_s = clock.seconds();
  return r;
}

detail::LoadLimits load_limits(const MeshLoadSettings& s, std::uintmax_t bytes) {
  return {s.timeout_s < 0 ? 10.0 + 10.0 * static_cast<double>(bytes) / 1e6 : s.timeout_s,
          s.deadline, s.progress};
}

}  // namespace

std::string_view to_string(LengthUnit u) {
  switch (u) {
    case LengthUnit::kAuto:
      return "auto";
    case LengthUnit::kMetre:
      return "m";
    case LengthUnit::kCentimetre:
      return "cm";
    case LengthUnit::kMillimetre:
      return "mm";
    case LengthUnit::kInch:
      return "in";
    case LengthUnit::kMicron:
      return "um";
    case LengthUnit::kFoot:
      return "ft";
  }
  return "?";
}

LengthUnit parse_length_unit(std::string_view s) {
  const std::string l = lower(std::string(s));
  if (l == "auto") return LengthUnit::kAuto;
  if (l == "m" || l == "metre" || l == "meter" || l == "metres" || l == "meters") {
    return LengthUnit::kMetre;
  }
  if (l == "cm" || l == "centimetre" || l == "centimeter") return LengthUnit::kCentimetre;
  if (l == "mm" || l == "millimetre" || l == "millimeter") return LengthUnit::kMillimetre;
  if (l == "in" || l == "inch" || l == "inches") return LengthUnit::kInch;
  if (l == "um" || l == "micron" || l == "microns" || l == "micrometre" || l == "micrometer") {
    return LengthUnit::kMicron;
  }
  if (l == "ft" || l == "foot" || l == "feet") return LengthUnit::kFoot;
  throw InputError("unknown length unit '" + std::string(s) +
                   "': use auto, m, cm, mm, um, in or ft");
}

double metres_per_unit(LengthUnit u) {
  switch (u) {
    case LengthUnit::kCentimetre:
      return 0.01;
    case LengthUnit::kMillimetre:
      return 0.001;
    case LengthUnit::kInch:
      return 0.0254;
    case LengthUnit::kMicron:
      return 1e-6;
    case LengthUnit::kFoot:
      return 0.3048;
    default:
      return 1.0;
  }
}

std::vector<std::string> supported_mesh_extensions() {
  return {"stl", "obj", "ply", "off", "3mf", "dae", "gltf", "glb"};
}

MeshLoadResult load_mesh_from_memory(std::span<const std::uint8_t> bytes, std::string_view format,
                                     const MeshLoadSettings& settings, std::string_view name) {
  Stopwatch clock;
  const std::string ext = lower(std::string(format));
  const auto limits = load_limits(settings, bytes.size());
  if (ext == "stl") return finish(detail::read_stl(bytes, name, limits), settings, name, clock);
  if (ext == "off") return finish(detail::read_off(bytes, name, limits), settings, name, clock);
  if (ext == "3mf") return finish(detail::read_3mf(bytes, name, limits), settings, name, clock);
  if (!detail::assimp_supports(ext)) {
    throw InputError(std::string(name) + ": unknown mesh format '." + ext +
                     "'; pickplan reads .stl .obj .ply .off .3mf .dae .gltf .glb");
  }
  return finish(detail::read_with_assimp("", bytes, ext, name, limits), settings, name, clock);
}

MeshLoadResult load_mesh(const std::filesystem::path& path, const MeshLoadSettings& settings) {
  Stopwatch clock;
  const std::string name = path.string();
  if (settings.deadline.expired()) detail::caller_budget_ran_out(name, -1);
  const std::uintmax_t size = check_regular_file(path, "mesh", settings.max_file_bytes);
  const std::string ext = extension_of(path);
  if (ext.empty()) {
    throw InputError(name +
                     ": no file extension; name the file .stl .obj .ply .off .3mf .dae "
                     ".gltf or .glb so the format is known");
  }
  if (ext == "stl" || ext == "off" || ext == "3mf") {  // pickplan's own readers
    const std::string content = read_regular_file(path, "mesh", settings.max_file_bytes);
    const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(content.data()),
                                              content.size());
    const auto limits = load_limits(settings, bytes.size());
    return finish(ext == "stl"   ? detail::read_stl(bytes, name, limits)
                  : ext == "off" ? detail::read_off(bytes, name, limits)
                                 : detail::read_3mf(bytes, name, limits),
                  settings, name, clock);
  }
  if (!detail::assimp_supports(ext)) {
    throw InputError(name + ": unknown mesh format '." + ext +
                     "'; pickplan reads .stl .obj .ply .off .3mf .dae .gltf .glb");
  }
  if (size == 0) throw InputError(name + ": the file is empty");
  return finish(detail::read_with_assimp(name, {}, ext, name, load_limits(settings, size)),
                settings, name, clock);
}

void save_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, LengthUnit unit) {
  const std::string name = path.string();
  const std::string ext = extension_of(path);
  const double s = 1.0 / metres_per_unit(unit);
  std::vector<Vec3> v = mesh.vertices();
  if (s != 1.0) {
    for (auto& p : v) p *= s;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].allFinite()) {
      throw InputError(name + ": vertex " + std::to_string(i) +
                       " has NaN/Inf coordinates in the output unit; refusing to write them "
                       "(`pickplan mesh repair` drops such triangles)");
    }
  }
  std::ostringstream out(std::ios::binary);
  if (ext == "stl") {
    detail::write_stl(v, mesh.triangles(), out);
  } else if (ext == "obj") {
    detail::write_obj(v, mesh.triangles(), out);
  } else if (ext == "ply") {
    detail::write_ply(v, mesh.triangles(), out);
  } else if (ext == "off") {
    detail::write_off(v, mesh.triangles(), out);
  } else {
    throw InputError(name + ": cannot write '." + ext + "'; use .stl .obj .ply or .off");
  }
  const std::filesystem::path tmp = path.string() + ".tmp-pickplan";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw InputError(name + ": cannot open for writing (does the folder exist?)");
    const std::string data = out.str();
    f.write(data.data(), static_cast<std::streamsize>(data.size()));
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw InputError(name + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(name + ": cannot replace the file: " + ec.message());
  }
}

}  // namespace pickplan::geometry
