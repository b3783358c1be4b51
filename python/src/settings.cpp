// The grasp generators' typed settings (grasp/generator_settings.hpp) as Python classes: every
// field readable and writable by its C++ name, defaults as in C++.
#include "bindings.hpp"
#include "pickplan/grasp/generator_settings.hpp"

#define PICKPLAN_FIELD(T, f) .def_readwrite(#f, &T::f)

namespace pickplan::python {

void add_settings(py::module_& m) {
  using geometry::MedialBallSettings;
  using geometry::PrimitiveFitSettings;
  using namespace grasp;
  py::class_<MedialBallSettings>(m, "MedialBallSettings", "medial balls: one per surface sample")
      .def(py::init<>())
      PICKPLAN_FIELD(MedialBallSettings, samples)
      PICKPLAN_FIELD(MedialBallSettings, max_iterations)
      PICKPLAN_FIELD(MedialBallSettings, denoise_angle)
      PICKPLAN_FIELD(MedialBallSettings, smooth_normals)
      PICKPLAN_FIELD(MedialBallSettings, touch_tolerance);
  py::class_<PrimitiveFitSettings>(m, "PrimitiveFitSettings", "box/cylinder/sphere/cone decomposition")
      .def(py::init<>())
      PICKPLAN_FIELD(PrimitiveFitSettings, samples)
      PICKPLAN_FIELD(PrimitiveFitSettings, max_error)
      PICKPLAN_FIELD(PrimitiveFitSettings, max_depth)
      PICKPLAN_FIELD(PrimitiveFitSettings, max_primitives)
      PICKPLAN_FIELD(PrimitiveFitSettings, split_gain)
      PICKPLAN_FIELD(PrimitiveFitSettings, split_planes)
      PICKPLAN_FIELD(PrimitiveFitSettings, min_split_fraction)
      PICKPLAN_FIELD(PrimitiveFitSettings, cones)
      PICKPLAN_FIELD(PrimitiveFitSettings, cone_gain);
  py::class_<SurfaceNormalSettings>(m, "SurfaceNormalSettings", "surface-normal planner")
      .def(py::init<>())
      PICKPLAN_FIELD(SurfaceNormalSettings, depth);
  py::class_<AntipodalSettings>(m, "AntipodalSettings", "antipodal planner")
      .def(py::init<>())
      PICKPLAN_FIELD(AntipodalSettings, cone_fraction)
      PICKPLAN_FIELD(AntipodalSettings, aperture_fraction)
      PICKPLAN_FIELD(AntipodalSettings, respect_closed_aperture)
      PICKPLAN_FIELD(AntipodalSettings, max_attempts);
  py::class_<PrimitivesSettings>(m, "PrimitivesSettings", "primitives planner (Miller rules)")
      .def(py::init<>())
      PICKPLAN_FIELD(PrimitivesSettings, fit)
      PICKPLAN_FIELD(PrimitivesSettings, min_part_aperture_fraction)
      PICKPLAN_FIELD(PrimitivesSettings, aperture_fraction)
      PICKPLAN_FIELD(PrimitivesSettings, cone_fraction)
      PICKPLAN_FIELD(PrimitivesSettings, depth_aperture_fraction)
      PICKPLAN_FIELD(PrimitivesSettings, side_angles)
      PICKPLAN_FIELD(PrimitivesSettings, sphere_directions)
      PICKPLAN_FIELD(PrimitivesSettings, tilt)
      PICKPLAN_FIELD(PrimitivesSettings, roll_jitter);
  py::class_<MedialCommonSettings>(m, "MedialCommonSettings", "what both medial planners share")
      .def(py::init<>())
      PICKPLAN_FIELD(MedialCommonSettings, balls)
      PICKPLAN_FIELD(MedialCommonSettings, min_object_angle)
      PICKPLAN_FIELD(MedialCommonSettings, aperture_fraction)
      PICKPLAN_FIELD(MedialCommonSettings, min_diameter)
      PICKPLAN_FIELD(MedialCommonSettings, rounds)
      PICKPLAN_FIELD(MedialCommonSettings, jitter)
      PICKPLAN_FIELD(MedialCommonSettings, prechecks)
      PICKPLAN_FIELD(MedialCommonSettings, cone_fraction)
      PICKPLAN_FIELD(MedialCommonSettings, max_retreat)
      PICKPLAN_FIELD(MedialCommonSettings, patch_tolerance)
      PICKPLAN_FIELD(MedialCommonSettings, virtual_jaw)
      PICKPLAN_FIELD(MedialCommonSettings, skip_repeats)
      PICKPLAN_FIELD(MedialCommonSettings, revolution_slices)
      PICKPLAN_FIELD(MedialCommonSettings, width_factor)
      PICKPLAN_FIELD(MedialCommonSettings, predict_closing)
      PICKPLAN_FIELD(MedialCommonSettings, fc_friction_fraction);
  py::class_<MedialSettings>(m, "MedialSettings", "medial planner")
      .def(py::init<>())
      PICKPLAN_FIELD(MedialSettings, common)
      PICKPLAN_FIELD(MedialSettings, slice_spacings)
      PICKPLAN_FIELD(MedialSettings, link_spacings)
      PICKPLAN_FIELD(MedialSettings, compact_spread)
      PICKPLAN_FIELD(MedialSettings, tree_sites)
      PICKPLAN_FIELD(MedialSettings, tree_branches)
      PICKPLAN_FIELD(MedialSettings, tree_min_chain);
  py::class_<MedialGridSettings>(m, "MedialGridSettings", "medial-grid planner")
      .def(py::init<>())
      PICKPLAN_FIELD(MedialGridSettings, common)
      PICKPLAN_FIELD(MedialGridSettings, neighbour_spacings)
      PICKPLAN_FIELD(MedialGridSettings, axis_ratio)
      PICKPLAN_FIELD(MedialGridSettings, point_spread)
      PICKPLAN_FIELD(MedialGridSettings, rim_offset)
      PICKPLAN_FIELD(MedialGridSettings, plane_inside);
}

std::any generator_settings(const py::object& s) {
  using namespace grasp;
  if (s.is_none()) return {};
  if (py::isinstance<SurfaceNormalSettings>(s)) return s.cast<SurfaceNormalSettings>();
  if (py::isinstance<AntipodalSettings>(s)) return s.cast<AntipodalSettings>();
  if (py::isinstance<PrimitivesSettings>(s)) return s.cast<PrimitivesSettings>();
  if (py::isinstance<MedialSettings>(s)) return s.cast<MedialSettings>();
  if (py::isinstance<MedialGridSettings>(s)) return s.cast<MedialGridSettings>();
  throw py::value_error("settings: give a planner's settings object (e.g. pickplan.AntipodalSettings())");
}

}  // namespace pickplan::python
