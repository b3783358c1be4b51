#pragma once
// ACRONYM-style HDF5 grasp files (Eppner, Mousavian, Fox: "ACRONYM: A Large-Scale Grasp
// Dataset Based on Simulation", ICRA 2021): one object, its grasps as 4 × 4 gripper poses.
//
// Layout (what write_acronym writes; read_acronym needs only object/file and
// grasps/transforms, everything else is optional):
//   object/file                      string   the mesh file
//   object/scale                     float64  metres per mesh-file unit
//   object/mass, object/volume, object/density   float64 (kg, m³, kg/m³; NaN: not closed)
//   object/com                       (3,)     centre of mass, m, object frame
//   object/inertia                   (3, 3)   about the centre of mass, kg m²
//   object/hash                      string   pickplan's mesh hash (SHA-256)
//   gripper/type                     string   the hand's name
//   grasps/transforms                (N, 4, 4) float64: the gripper frame (the hand's palm link)
//                                    in the object frame, metres
//   grasps/qualities/pickplan/epsilon        (N,) float64 Ferrari–Canny ε (NaN: none)
//   grasps/qualities/pickplan/force_closure  (N,) int32 0/1
//   grasps/qualities/pickplan/volume         (N,) float64 wrench-space volume (NaN: none)
//   grasps/pickplan/tcp_transforms   (N, 4, 4) float64: the TCP in the object frame
//   grasps/pickplan/ids              (N,) int64 grasp database ids
// ACRONYM's own files add grasps/qualities/flex/object_in_gripper (N,), read when present.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace pickplan::db {

struct AcronymFile {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string object_file{};
  double object_scale = 1;
  double object_mass = kNaN, object_volume = kNaN, object_density = kNaN;
  Eigen::Vector3d object_com = Eigen::Vector3d::Constant(kNaN);
  Eigen::Matrix3d object_inertia = Eigen::Matrix3d::Constant(kNaN);
  std::string object_hash{};
  std::string gripper{};
  std::vector<Eigen::Matrix4d> transforms{};      ///< gripper (palm link) frames
  std::vector<Eigen::Matrix4d> tcp_transforms{};  ///< empty or one per grasp
  std::vector<double> epsilon{}, volume{};        ///< empty or one per grasp
  std::vector<int> force_closure{};               ///< empty or one per grasp
  std::vector<std::int64_t> ids{};                ///< empty or one per grasp
  std::vector<double> object_in_gripper{};        ///< ACRONYM's flex label, when read
};

/// Writes `f` (every per-grasp array empty or of transforms.size()) to a new temporary file
/// beside `path`, renamed over it when complete. Throws InputError for mismatched sizes,
/// non-finite transforms, or a file that cannot be written.
void write_acronym(const std::filesystem::path& path, const AcronymFile& f);

/// Reads an ACRONYM-style file. Throws InputError naming the file and what is wrong: not
/// HDF5, a missing object/file or grasps/transforms, a transforms shape other than (N, 4, 4),
/// more than `max_grasps` grasps, transforms that are not rigid (rotation off by > 1e-6),
/// per-grasp arrays of another length.
AcronymFile read_acronym(const std::filesystem::path& path, std::size_t max_grasps = 10000000);

}  // namespace pickplan::db
