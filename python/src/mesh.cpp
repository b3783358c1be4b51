// Meshes: load a file or build from arrays; validation, repair, surface sampling, ray casting.
#include <pybind11/stl.h>

#include <cmath>
#include <limits>

#include <pybind11/eigen.h>

#include "bindings.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/geometry/raycaster.hpp"
#include "pickplan/geometry/repair.hpp"
#include "pickplan/geometry/sampling.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::python {
namespace {

using geometry::TriangleMesh;
using geometry::Vec3;

py::array_t<double> vec3_rows(const std::vector<Vec3>& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) w(i, k) = v[i][k];
  return a;
}

TriangleMesh mesh_from_arrays(const py::handle& vertices, const py::handle& faces) {
  const auto v = as_matrix(vertices, 3, "vertices");
  py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> f;
  try {
    f = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(faces);
  } catch (const py::error_already_set&) {
  }
  if (!f || f.ndim() != 2 || f.shape(1) != 3)
    throw py::value_error("faces: expected an integer array of shape (m, 3)");
  const auto fv = f.unchecked<2>();
  std::vector<geometry::Tri> tris(static_cast<std::size_t>(f.shape(0)));
  for (py::ssize_t i = 0; i < f.shape(0); ++i) {
    for (int k = 0; k < 3; ++k) {
      const std::int64_t x = fv(i, k);
      if (x < 0 || x >= v.shape(0))
        throw py::value_error("faces[" + std::to_string(i) + "][" + std::to_string(k) + "] = " +
                              std::to_string(x) + ": not a vertex index (0 ... " +
                              std::to_string(v.shape(0) - 1) + ")");
      tris[static_cast<std::size_t>(i)][k] = static_cast<std::uint32_t>(x);
    }
  }
  const auto vv = v.unchecked<2>();
  std::vector<Vec3> verts(static_cast<std::size_t>(v.shape(0)));
  for (py::ssize_t i = 0; i < v.shape(0); ++i) verts[i] = Vec3(vv(i, 0), vv(i, 1), vv(i, 2));
  return TriangleMesh(std::move(verts), std::move(tris));
}

py::dict info_dict(const TriangleMesh& mesh) {
  const auto r = geometry::validate_mesh(mesh);
  py::dict d;
  d["triangles"] = r.triangles;
  d["vertices"] = r.vertices;
  d["watertight"] = r.watertight;
  d["consistently_oriented"] = r.consistently_oriented;
  d["solid"] = r.solid;
  d["boundary_edges"] = r.boundary_edges;
  d["nonmanifold_edges"] = r.nonmanifold_edges;
  d["inconsistent_edges"] = r.inconsistent_edges;
  d["components"] = r.components;
  d["inward_components"] = r.inward_components;
  d["duplicate_vertices"] = r.duplicate_vertices;
  d["degenerate_triangles"] = r.degenerate_triangles;
  d["duplicate_triangles"] = r.duplicate_triangles;
  d["nonfinite_vertices"] = r.nonfinite_vertices;
  d["out_of_range_vertices"] = r.out_of_range_vertices;
  // |V| of a closed, consistently oriented mesh (also one facing inward); None otherwise.
  d["volume_m3"] = r.watertight && r.consistently_oriented && std::isfinite(r.signed_volume)
                       ? py::object(py::float_(std::abs(r.signed_volume)))
                       : py::object(py::none());
  d["surface_area_m2"] = mesh.total_area();
  d["issues"] = r.issues;
  return d;
}

}  // namespace

void add_mesh(py::module_& m) {
  py::class_<TriangleMesh>(m, "Mesh", "A triangle mesh in metres.")
      .def(py::init(&mesh_from_arrays), py::arg("vertices"), py::arg("faces"),
           "Mesh(vertices: (n, 3) float array in metres, faces: (m, 3) int array of vertex "
           "indices).\n\n>>> m = pickplan.Mesh([[0,0,0],[1,0,0],[0,1,0]], [[0,1,2]])")
      .def_property_readonly("vertices",
                             [](const TriangleMesh& t) { return vec3_rows(t.vertices()); },
                             "(n, 3) float64 array, a copy")
      .def_property_readonly(
          "faces",
          [](const TriangleMesh& t) {
            py::array_t<std::uint32_t> a(
                {static_cast<py::ssize_t>(t.num_triangles()), py::ssize_t{3}});
            auto w = a.mutable_unchecked<2>();
            for (std::size_t i = 0; i < t.num_triangles(); ++i)
              for (int k = 0; k < 3; ++k) w(i, k) = t.triangle(i)[k];
            return a;
          },
          "(m, 3) uint32 array of vertex indices, a copy")
      .def_property_readonly("num_vertices", &TriangleMesh::num_vertices)
      .def_property_readonly("num_triangles", &TriangleMesh::num_triangles)
      .def("__repr__", [](const TriangleMesh& t) {
        return "<pickplan.Mesh " + std::to_string(t.num_vertices()) + " vertices, " +
               std::to_string(t.num_triangles()) + " triangles>";
      });

  m.def(
      "load_mesh",
      [](const std::string& path, const std::string& unit, double timeout_s) {
        geometry::MeshLoadSettings s;
        s.unit = geometry::parse_length_unit(unit);
        s.timeout_s = timeout_s;
        geometry::MeshLoadResult r;
        {
          py::gil_scoped_release free;
          r = geometry::load_mesh(path, s);
        }
        py::dict info;
        info["file"] = path;
        info["format"] = r.format;
        info["unit"] = std::string(geometry::to_string(r.unit_assumed));
        info["unit_guessed"] = r.unit_guessed;
        info["unit_declared"] =
            r.unit_declared.empty() ? py::object(py::none()) : py::object(py::str(r.unit_declared));
        info["size_warning"] =
            r.size_warning.empty() ? py::object(py::none()) : py::object(py::str(r.size_warning));
        info["warnings"] = r.warnings;
        info["load_time_s"] = r.load_time_s;
        return py::make_tuple(std::move(r.mesh), info);
      },
      py::arg("path"), py::arg("unit") = "auto", py::arg("timeout_s") = -1.0,
      "Reads a mesh file (.stl .obj .ply .off .3mf .dae .gltf .glb) in metres: (Mesh, info) "
      "with info's keys as `pickplan mesh info --json` names them (file, format, unit, "
      "unit_guessed, unit_declared, size_warning, warnings, load_time_s). unit: auto, m, cm, "
      "mm, um, in, ft (a unit the file declares wins). Raises InputError (a ValueError).\n\n"
      ">>> mesh, info = pickplan.load_mesh('data/objects/bracket.stl')");

  m.def("mesh_info", &info_dict, py::arg("mesh"),
        "Validation as `pickplan mesh info --json` reports it: triangles, vertices, watertight, "
        "consistently_oriented, solid, edge and component counts, volume_m3 (None unless "
        "closed and oriented), surface_area_m2, issues.");

  m.def(
      "repair_mesh",
      [](const TriangleMesh& mesh, double weld) {
        geometry::MeshRepairSettings s;
        s.weld_tolerance = weld;
        auto r = geometry::repair_mesh(mesh, s);
        return py::make_tuple(std::move(r.mesh), r.changes);
      },
      py::arg("mesh"), py::arg("weld") = 0.0,
      "`pickplan mesh repair`: weld (weld m; 0 = 1e-7 × the bounding-box diagonal), drop broken "
      "and duplicate triangles, orient shells outward. Returns (Mesh, changes).");

  m.def(
      "sample_surface",
      [](const TriangleMesh& mesh, std::size_t n, std::uint64_t seed) {
        const auto s = geometry::sample_surface(mesh, n, seed);
        std::vector<Vec3> p(s.size()), nn(s.size());
        py::array_t<std::uint32_t> tri(static_cast<py::ssize_t>(s.size()));
        auto t = tri.mutable_unchecked<1>();
        for (std::size_t i = 0; i < s.size(); ++i) {
          p[i] = s[i].point;
          nn[i] = s[i].normal;
          t(i) = s[i].triangle;
        }
        return py::make_tuple(vec3_rows(p), vec3_rows(nn), tri);
      },
      py::arg("mesh"), py::arg("n"), py::arg("seed") = 0,
      "n points uniform over the surface: (points (n, 3), normals (n, 3), triangles (n,)). "
      "Same seed, same points.");

  m.def(
      "save_mesh",
      [](const TriangleMesh& mesh, const std::string& path, const std::string& unit) {
        geometry::save_mesh(mesh, path, geometry::parse_length_unit(unit));
      },
      py::arg("mesh"), py::arg("path"), py::arg("unit") = "m",
      "Writes .stl (binary), .obj, .ply (binary) or .off in `unit` (m, cm, mm, um, in, ft).");
  // `pickplan mesh generate`: closed, outward-oriented analytic shapes (metres).
  m.def("make_box", [](const Eigen::Vector3d& size) { return geometry::make_box(size); },
        py::arg("size"), "a box with edge lengths size (x, y, z), centred at the origin");
  m.def("make_sphere", [](double r, int subdivisions) { return geometry::make_icosphere(r, subdivisions); },
        py::arg("radius"), py::arg("subdivisions") = 4, "an icosphere");
  m.def("make_cylinder", &geometry::make_cylinder, py::arg("radius"), py::arg("height"),
        py::arg("segments") = 48, "a cylinder along z");
  m.def("make_torus", &geometry::make_torus, py::arg("major"), py::arg("minor"),
        py::arg("major_segments") = 48, py::arg("minor_segments") = 24, "a torus about z");
  m.def("make_demo_bracket", &geometry::make_demo_bracket,
        "the demo L-bracket shipped as data/objects/bracket.stl");

  py::class_<geometry::RayCaster>(m, "RayCaster", "Nearest-hit ray casting against one mesh (Embree).")
      .def(py::init<const TriangleMesh&>(), py::arg("mesh"))
      .def(
          "intersect",
          [](const geometry::RayCaster& rc, const py::handle& origins, const py::handle& dirs,
             double tmax) {
            const auto o = as_matrix(origins, 3, "origins");
            const auto d = as_matrix(dirs, 3, "directions");
            if (o.shape(0) != d.shape(0))
              throw py::value_error("origins and directions: " + std::to_string(o.shape(0)) +
                                    " and " + std::to_string(d.shape(0)) + " rows; give as many");
            const auto n = static_cast<std::size_t>(o.shape(0));
            std::vector<geometry::Ray> rays(n);
            const auto ov = o.unchecked<2>(), dv = d.unchecked<2>();
            for (std::size_t i = 0; i < n; ++i) {
              rays[i].origin = Vec3(ov(i, 0), ov(i, 1), ov(i, 2));
              rays[i].dir = Vec3(dv(i, 0), dv(i, 1), dv(i, 2));
              rays[i].tmax = tmax;
            }
            std::vector<geometry::RayHit> hits(n);
            {
              py::gil_scoped_release free;
              rc.intersect(rays, hits);
            }
            py::array_t<double> t(static_cast<py::ssize_t>(n));
            py::array_t<std::int64_t> tri(static_cast<py::ssize_t>(n));
            auto tw = t.mutable_unchecked<1>();
            auto fw = tri.mutable_unchecked<1>();
            for (std::size_t i = 0; i < n; ++i) {
              tw(i) = hits[i].hit ? hits[i].t : std::numeric_limits<double>::infinity();
              fw(i) = hits[i].hit ? static_cast<std::int64_t>(hits[i].triangle) : -1;
            }
            return py::make_tuple(t, tri);
          },
          py::arg("origins"), py::arg("directions"),
          py::arg("tmax") = std::numeric_limits<double>::infinity(),
          "Nearest hits of n rays: (t (n,), triangle (n,)); a miss is t = inf, triangle -1.");
}

}  // namespace pickplan::python
