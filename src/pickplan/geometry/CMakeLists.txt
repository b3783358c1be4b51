pickplan_module(geometry
  SOURCES
    mesh.cpp
    primitives.cpp
    mesh_io.cpp
    detail/stl_reader.cpp
    detail/off_reader.cpp
    detail/format_probe.cpp
    detail/threemf_reader.cpp
    detail/assimp_reader.cpp
    detail/mesh_writers.cpp
    validate.cpp
    repair.cpp
    mass_properties.cpp
    bounding.cpp
    sampling.cpp
    mesh_bvh.cpp
    raycaster.cpp
    primitive_fit.cpp
    medial_axis.cpp
    convex_decomposition.cpp
    detail/convex_cell.cpp
    resting.cpp
  PUBLIC_DEPS pickplan::core Eigen3::Eigen
  PRIVATE_DEPS assimp::assimp ZLIB::ZLIB embree Qhull::qhull_r)
