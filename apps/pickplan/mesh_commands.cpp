// `pickplan mesh ...`: info, repair, generate.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/log.hpp"
#include "pickplan/geometry/bounding.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/repair.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::cli {
namespace {

using geometry::Vec3;
using nlohmann::json;

void apply_verbosity(const Globals& g) {
  log::set_level(g.verbosity >= 2   ? log::Level::kDebug
                 : g.verbosity == 1 ? log::Level::kInfo
                                    : log::Level::kWarn);
}

geometry::TriangleMesh flipped(const geometry::TriangleMesh& m) {
  std::vector<geometry::Tri> t = m.triangles();
  for (auto& f : t) std::swap(f[1], f[2]);
  return geometry::TriangleMesh(m.vertices(), std::move(t));
}

json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json mat(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return rows;
}

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof(b), f, x);
  return b;
}
std::string fmt3(const Vec3& v) {
  char b[128];
  std::snprintf(b, sizeof(b), "%.6g %.6g %.6g", v.x(), v.y(), v.z());
  return b;
}

struct InfoOptions {
  std::string file;
  std::string unit = "auto";
  double density = 1000;
};

int run_info(const Globals& g, const InfoOptions& o) {
  apply_verbosity(g);
  const auto loaded = load_object_mesh(g, o.file, o.unit);
  if (!loaded.unit_note.empty() && !g.json) log::warn(loaded.unit_note);
  const auto& mesh = loaded.mesh;
  const auto report = geometry::validate_mesh(mesh);
  std::vector<std::string> issues = loaded.warnings;
  if (!loaded.size_warning.empty()) issues.push_back(loaded.size_warning);
  issues.insert(issues.end(), report.issues.begin(), report.issues.end());

  json j;
  j["file"] = o.file;
  j["format"] = loaded.format;
  j["unit"] = std::string(geometry::to_string(loaded.unit_assumed));
  j["unit_assumed"] = j["unit"];
  j["unit_guessed"] = loaded.unit_guessed;
  j["unit_declared"] = loaded.unit_declared.empty() ? json() : json(loaded.unit_declared);
  if (!loaded.unit_note.empty()) j["unit_note"] = loaded.unit_note;
  j["size_warning"] = loaded.size_warning.empty() ? json() : json(loaded.size_warning);
  j["triangles"] = report.triangles;
  j["vertices"] = report.vertices;
  j["file_vertices"] = loaded.file_vertices;
  j["watertight"] = report.watertight;
  j["consistently_oriented"] = report.consistently_oriented;
  j["solid"] = report.solid;
  j["boundary_edges"] = report.boundary_edges;
  j["nonmanifold_edges"] = report.nonmanifold_edges;
  j["inconsistent_edges"] = report.inconsistent_edges;
  j["components"] = report.components;
  j["inward_components"] = report.inward_components;
  j["duplicate_vertices"] = report.duplicate_vertices;
  j["degenerate_triangles"] = report.degenerate_triangles;
  j["duplicate_triangles"] = report.duplicate_triangles;
  j["nonfinite_vertices"] = report.nonfinite_vertices;
  j["out_of_range_vertices"] = report.out_of_range_vertices;
  const bool computable = report.finite && report.in_range;
  j["surface_area_m2"] = report.in_range ? json(mesh.total_area()) : json();
  const auto& box = mesh.bounds();
  j["bbox_min_m"] = box.empty() ? json() : vec(box.min);
  j["bbox_max_m"] = box.empty() ? json() : vec(box.max);
  j["extent_m"] = vec(box.extent());
  j["volume_m3"] = nullptr;
  j["center_of_mass_m"] = nullptr;
  std::optional<geometry::MassProperties> mp;
  // A closed mesh that faces inward gets the mass properties of its outward twin; its issue
  // line says that it faces inward.
  const bool inward = !report.solid && computable && report.watertight &&
                      report.consistently_oriented && report.signed_volume < 0;
  if (report.solid || inward) {
    mp = geometry::compute_mass_properties(inward ? flipped(mesh) : mesh, o.density);
    j["volume_m3"] = mp->volume;
    j["center_of_mass_m"] = vec(mp->center_of_mass);
    j["density_kg_m3"] = o.density;
    j["mass_kg"] = mp->mass;
    j["inertia_kg_m2"] = mat(mp->inertia);
    j["principal_moments_kg_m2"] = vec(mp->principal_moments);
  }
  if (computable) {
    const auto obb = geometry::compute_pca_obb(mesh);
    j["obb"] = {{"center_m", vec(obb.center)},
                {"axes", mat(obb.axes)},
                {"half_extents_m", vec(obb.half_extents)}};
    try {
      const auto hull = geometry::convex_hull(mesh);
      j["convex_hull_volume_m3"] = geometry::validate_mesh(hull).signed_volume;
      j["convex_hull_vertices"] = hull.num_vertices();
    } catch (const InputError&) {
      j["convex_hull_volume_m3"] = 0.0;  // flat part: the hull has no volume
    }
  }
  j["load_time_s"] = loaded.load_time_s;
  j["issues"] = issues;
  const int code = computable ? 0 : 2;

  if (g.json) {
    std::cout << j.dump(2) << "\n";
    return code;
  }
  auto& out = std::cout;
  out << "file        " << o.file << " (" << loaded.format << ", "
      << fmt("%.3f", loaded.load_time_s * 1e3) << " ms)\n";
  out << "unit        " << geometry::to_string(loaded.unit_assumed)
      << (loaded.unit_guessed            ? " (guessed; --unit to set)"
          : loaded.unit_declared.empty() ? ""
                                         : " (" + loaded.unit_declared + ")")
      << "\n";
  out << "triangles   " << report.triangles << "\nvertices    " << report.vertices << "\n";
  out << "components  " << report.components << "\n";
  out << "watertight  " << (report.watertight ? "yes" : "no") << "    oriented "
      << (report.consistently_oriented ? "yes" : "no") << "\n";
  out << "bbox (m)    " << fmt3(box.min) << "  ..  " << fmt3(box.max) << "\n";
  out << "extent (m)  " << fmt3(box.extent()) << "\n";
  out << "area (m²)   " << (report.in_range ? fmt("%.6g", mesh.total_area()) : "n/a") << "\n";
  if (j.contains("obb")) {
    out << "OBB extents (m) "
        << fmt3(2 * Vec3(j["obb"]["half_extents_m"][0], j["obb"]["half_extents_m"][1],
                         j["obb"]["half_extents_m"][2]))
        << "\n";
    out << "convex hull (m³) " << fmt("%.6g", j["convex_hull_volume_m3"].get<double>()) << "\n";
  }
  if (mp) {
    out << "volume (m³) " << fmt("%.6g", mp->volume)
        << (inward ? " (of the outward-facing mesh; this one faces inward)" : "") << "\n";
    out << "mass (kg)   " << fmt("%.6g", mp->mass) << " at " << fmt("%g", o.density) << " kg/m³\n";
    out << "centre of mass (m) " << fmt3(mp->center_of_mass) << "\n";
  } else {
    out << "volume      n/a ("
        << (computable ? "the mesh is not a closed, oriented solid" : "coordinates out of range")
        << ")\n";
  }
  if (issues.empty()) {
    out << "issues      none\n";
  } else {
    out << "issues\n";
    for (const auto& s : issues) out << "  - " << s << "\n";
  }
  return code;
}

struct RepairOptions {
  std::string in, out;
  std::string unit = "auto";
  std::string out_unit;
  double weld = -1;
};

int run_repair(const Globals& g, const RepairOptions& o) {
  apply_verbosity(g);
  const auto loaded = load_object_mesh(g, o.in, o.unit);
  if (!loaded.unit_note.empty() && !g.json) log::warn(loaded.unit_note);
  const auto before = geometry::validate_mesh(loaded.mesh);
  if (!before.in_range) {
    const auto n = before.out_of_range_vertices;
    throw InputError(o.in + ": " + std::to_string(n) + (n == 1 ? " vertex has" : " vertices have") +
                     " coordinates beyond ±1e9 m (read as " +
                     std::string(geometry::to_string(loaded.unit_assumed)) +
                     "): no part is that big, and repairing would write Inf/NaN; the file is "
                     "corrupt or its unit is wrong (check it with `pickplan mesh info`, or "
                     "pass --unit)");
  }
  geometry::MeshRepairSettings rs;
  rs.weld_tolerance = o.weld;
  const auto repaired = geometry::repair_mesh(loaded.mesh, rs);
  if (repaired.mesh.empty()) {
    throw InputError(o.in + ": nothing left after repair (every triangle was broken)");
  }
  const auto after = geometry::validate_mesh(repaired.mesh);
  const auto out_unit =
      o.out_unit.empty() ? loaded.unit_assumed : geometry::parse_length_unit(o.out_unit);
  geometry::save_mesh(repaired.mesh, o.out, out_unit);
  if (g.json) {
    json j;
    j["input"] = o.in;
    j["output"] = o.out;
    j["unit"] = std::string(geometry::to_string(loaded.unit_assumed));
    j["unit_assumed"] = j["unit"];
    j["unit_guessed"] = loaded.unit_guessed;
    j["size_warning"] = loaded.size_warning.empty() ? json() : json(loaded.size_warning);
    j["output_unit"] = std::string(geometry::to_string(out_unit));
    j["changes"] = repaired.changes;
    j["triangles_before"] = before.triangles;
    j["triangles_after"] = after.triangles;
    j["watertight"] = after.watertight;
    j["solid"] = after.solid;
    j["issues_before"] = before.issues;
    j["issues_after"] = after.issues;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "wrote " << o.out << " (" << after.triangles << " triangles, "
            << geometry::to_string(out_unit) << ")\n";
  if (repaired.changes.empty()) std::cout << "changes: none (the mesh was already clean)\n";
  for (const auto& c : repaired.changes) std::cout << "  - " << c << "\n";
  if (!after.issues.empty()) {
    std::cout << "remaining issues:\n";
    for (const auto& s : after.issues) std::cout << "  - " << s << "\n";
  }
  return 0;
}

struct GenerateOptions {
  std::string shape, out;
  double size_x = 0.1, size_y = 0.06, size_z = 0.04;
  double radius = 0.03, height = 0.1, minor = 0.01;
  int segments = 48;
  std::string unit = "m";
};

int run_generate(const Globals& g, const GenerateOptions& o) {
  apply_verbosity(g);
  geometry::TriangleMesh m;
  if (o.shape == "box") {
    m = geometry::make_box(Vec3(o.size_x, o.size_y, o.size_z));
  } else if (o.shape == "sphere") {
    m = geometry::make_icosphere(o.radius, 4);
  } else if (o.shape == "cylinder") {
    m = geometry::make_cylinder(o.radius, o.height, o.segments);
  } else if (o.shape == "torus") {
    m = geometry::make_torus(o.radius, o.minor, o.segments, std::max(8, o.segments / 2));
  } else if (o.shape == "bracket") {
    m = geometry::make_demo_bracket();
  } else {
    throw InputError("unknown shape '" + o.shape +
                     "': use box, sphere, cylinder, torus or bracket");
  }
  geometry::save_mesh(m, o.out, geometry::parse_length_unit(o.unit));
  std::cout << "wrote " << o.out << " (" << m.num_triangles() << " triangles)\n";
  return 0;
}

}  // namespace

void add_mesh_commands(CLI::App& app, Globals& g) {
  auto* mesh = app.add_subcommand("mesh", "load, check, repair and generate meshes");
  mesh->require_subcommand(1);

  auto info_opts = std::make_shared<InfoOptions>();
  auto* info =
      mesh->add_subcommand("info", "load a mesh and report what is in it and what is wrong");
  info->add_option("FILE", info_opts->file, "mesh file (.stl .obj .ply .off .3mf .dae .gltf .glb)")
      ->required();
  info->add_option("--unit", info_opts->unit, "unit of the file: auto, m, cm, mm, um, in, ft")
      ->capture_default_str();
  info->add_option("--density", info_opts->density, "density in kg/m³ for mass and inertia")
      ->capture_default_str();
  info->add_flag("--json", g.json, "print JSON for machines");
  info->footer(
      "Example:\n  pickplan mesh info data/objects/bracket.stl --json\n"
      "Exit code 2 when the file cannot be read or has NaN/Inf or out-of-range coordinates.");
  info->callback(
      [&g, info_opts] { g.exit_code = guarded(g, [&] { return run_info(g, *info_opts); }); });

  auto rep_opts = std::make_shared<RepairOptions>();
  auto* rep =
      mesh->add_subcommand("repair", "weld, drop broken faces, orient outward, write a new file");
  rep->add_option("IN", rep_opts->in, "input mesh")->required();
  rep->add_option("OUT", rep_opts->out, "output mesh (.stl .obj .ply .off)")->required();
  rep->add_option("--unit", rep_opts->unit, "unit of the input: auto, m, cm, mm, um, in, ft")
      ->capture_default_str();
  rep->add_option("--out-unit", rep_opts->out_unit, "unit to write (default: the input's)");
  rep->add_option("--weld", rep_opts->weld,
                  "weld tolerance in metres (default 1e-7 × bounding-box diagonal; 0 = off)");
  rep->add_flag("--json", g.json, "print JSON for machines");
  rep->footer("Example:\n  pickplan mesh repair scan.stl scan-fixed.stl --unit mm");
  rep->callback(
      [&g, rep_opts] { g.exit_code = guarded(g, [&] { return run_repair(g, *rep_opts); }); });

  auto gen_opts = std::make_shared<GenerateOptions>();
  auto* gen = mesh->add_subcommand("generate", "write a closed mesh of an analytic shape");
  gen->add_option("SHAPE", gen_opts->shape,
                  "box, sphere, cylinder, torus or bracket (the demo part)")
      ->required();
  gen->add_option("OUT", gen_opts->out, "output mesh (.stl .obj .ply .off)")->required();
  gen->add_option("--size-x", gen_opts->size_x, "box size along x (m)")->capture_default_str();
  gen->add_option("--size-y", gen_opts->size_y, "box size along y (m)")->capture_default_str();
  gen->add_option("--size-z", gen_opts->size_z, "box size along z (m)")->capture_default_str();
  gen->add_option("--radius", gen_opts->radius, "sphere/cylinder radius, torus major radius (m)")
      ->capture_default_str();
  gen->add_option("--height", gen_opts->height, "cylinder height (m)")->capture_default_str();
  gen->add_option("--minor", gen_opts->minor, "torus tube radius (m)")->capture_default_str();
  gen->add_option("--segments", gen_opts->segments, "segments around the axis")
      ->check(CLI::Range(3, 100000))
      ->capture_default_str();
  gen->add_option("--unit", gen_opts->unit, "unit to write: m, cm, mm, um, in, ft")
      ->capture_default_str();
  gen->footer(
      "Example:\n  pickplan mesh generate cylinder can.stl --radius 0.033 --height 0.1 --unit mm");
  gen->callback(
      [&g, gen_opts] { g.exit_code = guarded(g, [&] { return run_generate(g, *gen_opts); }); });
}

geometry::MeshLoadResult load_object_mesh(const Globals& g, const std::string& path,
                                          const std::string& unit, const Deadline& deadline) {
  geometry::MeshLoadSettings ls;
  ls.unit = geometry::parse_length_unit(unit);
  ls.deadline = deadline;
  ProgressLine line;
  if (line.enabled()) {
    ls.progress = [&](double t) {
      if (t < 0.5) return;
      char secs[32];
      std::snprintf(secs, sizeof(secs), "%.1f s", t);
      line.show("loading " + path + ": " + secs);
    };
  }
  auto loaded = geometry::load_mesh(path, ls);
  if (!loaded.size_warning.empty() && !g.json) log::warn(loaded.size_warning);
  return loaded;
}

}  // namespace pickplan::cli
