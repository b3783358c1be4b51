#include "pickplan/db/acronym.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"

namespace pickplan::db {

namespace fs = std::filesystem;

namespace {

/// One HDF5 handle, closed by `close` when it goes away.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

/// HDF5 prints its error stack to stderr by default; pickplan reports errors itself.
void quiet_hdf5() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

// ---------------------------------------------------------------------------------- writing

class Writer {
 public:
  Writer(hid_t file, std::string what) : file_(file), what_(std::move(what)) {
    H5Pset_create_intermediate_group(lcpl_.get(), 1);
  }

  void doubles(const char* name, const std::vector<hsize_t>& dims, const double* data) {
    dataset(name, dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data);
  }
  void scalar(const char* name, double v) { doubles(name, {}, &v); }
  void ints(const char* name, const std::vector<int>& v) {
    dataset(name, {v.size()}, H5T_STD_I32LE, H5T_NATIVE_INT, v.data());
  }
  void int64s(const char* name, const std::vector<std::int64_t>& v) {
    dataset(name, {v.size()}, H5T_STD_I64LE, H5T_NATIVE_INT64, v.data());
  }
  void string(const char* name, const std::string& s) {
    const Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    make_parents(name);
    const Handle d(H5Dcreate2(file_, name, type.get(), space.get(), lcpl_.get(), dcpl_.get(),
                              H5P_DEFAULT),
                   H5Dclose);
    const char* p = s.c_str();
    check(d.ok() && H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) >= 0, name);
  }
  void matrices(const char* name, const std::vector<Eigen::Matrix4d>& ms) {
    std::vector<double> rows(ms.size() * 16);  // (N, 4, 4) row-major
    for (std::size_t i = 0; i < ms.size(); ++i) {
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) rows[i * 16 + r * 4 + c] = ms[i](r, c);
      }
    }
    doubles(name, {ms.size(), 4, 4}, rows.data());
  }

 private:
  /// A dataset of `dims` (empty: a scalar) stored as `file_type`, written from `data` in
  /// `memory_type`.
  void dataset(const char* name, const std::vector<hsize_t>& dims, hid_t file_type,
               hid_t memory_type, const void* data) {
    const Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                       H5Sclose);
    make_parents(name);
    const Handle d(H5Dcreate2(file_, name, file_type, space.get(), lcpl_.get(), dcpl_.get(),
                              H5P_DEFAULT),
                   H5Dclose);
    check(d.ok() && H5Dwrite(d.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0,
          name);
  }
  /// The groups above `name` ("a/b" of "a/b/c"), created without modification times.
  void make_parents(const char* name) {
    const std::string path = name;
    for (auto slash = path.find('/'); slash != std::string::npos; slash = path.find('/', slash + 1)) {
      const std::string group = path.substr(0, slash);
      if (H5Lexists(file_, group.c_str(), H5P_DEFAULT) > 0) continue;
      const Handle g(H5Gcreate2(file_, group.c_str(), H5P_DEFAULT, gcpl_.get(), H5P_DEFAULT),
                     H5Gclose);
      check(g.ok(), group.c_str());
    }
  }
  static hid_t untimed(hid_t cls) {
    const hid_t p = H5Pcreate(cls);
    if (p >= 0) H5Pset_obj_track_times(p, false);
    return p;
  }
  void check(bool ok, const char* name) const {
    if (!ok) throw InputError(what_ + ": cannot write " + name + " (disk full?)");
  }
  hid_t file_;
  std::string what_;
  Handle lcpl_{H5Pcreate(H5P_LINK_CREATE), H5Pclose};
  // Objects are written without creation/modification times: the same grasps give the same
  // bytes.
  Handle dcpl_{untimed(H5P_DATASET_CREATE), H5Pclose};
  Handle gcpl_{untimed(H5P_GROUP_CREATE), H5Pclose};
};

void require_rigid(const Eigen::Matrix4d& m, const std::string& where) {
  if (!m.allFinite()) throw InputError(where + ": not finite");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      std::abs(r.determinant() - 1) > 1e-6 ||
      (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw InputError(where + ": not a rigid transform (rotation + translation, last row 0 0 0 1)");
  }
}

// ---------------------------------------------------------------------------------- reading

class Reader {
 public:
  Reader(hid_t file, std::string what) : file_(file), what_(std::move(what)) {}

  bool exists(const std::string& path) const {
    std::size_t pos = 0;
    while (true) {
      pos = path.find('/', pos + 1);
      const std::string part = path.substr(0, pos);
      if (H5Lexists(file_, part.c_str(), H5P_DEFAULT) <= 0) return false;
      if (pos == std::string::npos) return true;
    }
  }
  /// The dataset's dimensions; InputError when it is missing (and `required`).
  std::vector<hsize_t> dims(const std::string& name) const {
    const Handle d(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw InputError(what_ + ": " + name + " is not a dataset");
    const Handle space(H5Dget_space(d.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0 || rank > 8) throw InputError(what_ + ": " + name + ": unreadable shape");
    std::vector<hsize_t> out(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(space.get(), out.data(), nullptr);
    return out;
  }
  std::vector<double> doubles(const std::string& name, std::size_t expected) const {
    return read<double>(name, expected, H5T_NATIVE_DOUBLE);
  }
  template <class T>
  std::vector<T> read(const std::string& name, std::size_t expected, hid_t type) const {
    const auto shape = dims(name);
    std::size_t n = 1;
    for (const auto x : shape) n *= static_cast<std::size_t>(x);
    if (n != expected) {
      throw InputError(what_ + ": " + name + " holds " + std::to_string(n) + " values, " +
                       std::to_string(expected) + " expected (" + shape_text(shape) + ")");
    }
    std::vector<T> out(n);
    const Handle d(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (n > 0 && H5Dread(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
      throw InputError(what_ + ": " + name + ": not numbers");
    }
    return out;
  }
  std::string string(const std::string& name) const {
    const Handle d(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw InputError(what_ + ": " + name + " is not a dataset");
    const Handle type(H5Dget_type(d.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING) {
      throw InputError(what_ + ": " + name + " is not a string");
    }
    const Handle space(H5Dget_space(d.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) {
      throw InputError(what_ + ": " + name + " is not one string");
    }
    const Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    if (H5Tis_variable_str(type.get()) > 0) {
      H5Tset_size(mem.get(), H5T_VARIABLE);
      char* p = nullptr;
      if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0 || p == nullptr) {
        throw InputError(what_ + ": " + name + ": unreadable string");
      }
      std::string s(p, strnlen(p, 1 << 16));
      H5free_memory(p);
      return s;
    }
    const std::size_t size = H5Tget_size(type.get());
    if (size == 0 || size > (1 << 16)) throw InputError(what_ + ": " + name + ": string too long");
    H5Tset_size(mem.get(), size + 1);
    std::string buf(size + 1, '\0');
    if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) {
      throw InputError(what_ + ": " + name + ": unreadable string");
    }
    buf.resize(strnlen(buf.c_str(), size));
    return buf;
  }
  std::vector<Eigen::Matrix4d> matrices(const std::string& name, std::size_t max) const {
    const auto shape = dims(name);
    if (shape.size() != 3 || shape[1] != 4 || shape[2] != 4) {
      throw InputError(what_ + ": " + name + " has shape " + shape_text(shape) +
                       "; (N, 4, 4) expected");
    }
    if (shape[0] > max) {
      throw InputError(what_ + ": " + name + " holds " + std::to_string(shape[0]) +
                       " grasps; at most " + std::to_string(max) + " are read");
    }
    const auto flat = doubles(name, static_cast<std::size_t>(shape[0]) * 16);
    std::vector<Eigen::Matrix4d> out(static_cast<std::size_t>(shape[0]));
    for (std::size_t i = 0; i < out.size(); ++i) {
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) out[i](r, c) = flat[i * 16 + r * 4 + c];
      }
      require_rigid(out[i], what_ + ": " + name + "[" + std::to_string(i) + "]");
    }
    return out;
  }

 private:
  static std::string shape_text(const std::vector<hsize_t>& s) {
    std::string t = "(";
    for (std::size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
    return t + (s.size() == 1 ? ",)" : ")");
  }
  hid_t file_;
  std::string what_;
};

}  // namespace

void write_acronym(const fs::path& path, const AcronymFile& f) {
  quiet_hdf5();
  const std::size_t n = f.transforms.size();
  const std::string what = path.string();
  const auto check_size = [&](std::size_t size, const char* name) {
    if (size != 0 && size != n) {
      throw InputError(what + ": " + name + " has " + std::to_string(size) + " entries for " +
                       std::to_string(n) + " grasps");
    }
  };
  check_size(f.tcp_transforms.size(), "tcp_transforms");
  check_size(f.epsilon.size(), "epsilon");
  check_size(f.volume.size(), "volume");
  check_size(f.force_closure.size(), "force_closure");
  check_size(f.ids.size(), "ids");
  for (std::size_t i = 0; i < n; ++i) require_rigid(f.transforms[i], "grasp " + std::to_string(i));
  std::string tmp = path.string() + ".XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) throw InputError(what + ": cannot write here; check the folder and its permissions");
  ::close(fd);
  try {
    {
      const Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
      H5Pset_obj_track_times(fcpl.get(), false);  // the root group without times, as the rest
      const Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
      if (!file.ok()) throw InputError(what + ": cannot create an HDF5 file here");
      Writer w(file.get(), what);
      w.string("object/file", f.object_file);
      w.scalar("object/scale", f.object_scale);
      w.scalar("object/mass", f.object_mass);
      w.scalar("object/volume", f.object_volume);
      w.scalar("object/density", f.object_density);
      w.doubles("object/com", {3}, f.object_com.data());
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> inertia = f.object_inertia;
      w.doubles("object/inertia", {3, 3}, inertia.data());
      w.string("object/hash", f.object_hash);
      w.string("gripper/type", f.gripper);
      w.matrices("grasps/transforms", f.transforms);
      if (!f.epsilon.empty()) w.doubles("grasps/qualities/pickplan/epsilon", {n}, f.epsilon.data());
      if (!f.force_closure.empty()) w.ints("grasps/qualities/pickplan/force_closure", f.force_closure);
      if (!f.volume.empty()) w.doubles("grasps/qualities/pickplan/volume", {n}, f.volume.data());
      if (!f.tcp_transforms.empty()) w.matrices("grasps/pickplan/tcp_transforms", f.tcp_transforms);
      if (!f.ids.empty()) w.int64s("grasps/pickplan/ids", f.ids);
      if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) throw InputError(what + ": write failed");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw InputError(what + ": cannot replace the file (" + ec.message() + ")");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

AcronymFile read_acronym(const fs::path& path, std::size_t max_grasps) {
  quiet_hdf5();
  const std::string what = path.string();
  (void)check_regular_file(path, "ACRONYM grasp file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    throw InputError(what + ": not an HDF5 file (an ACRONYM grasp file is HDF5: "
                            "grasps/transforms (N, 4, 4), object/file)");
  }
  const Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw InputError(what + ": the HDF5 file cannot be opened (damaged?)");
  const Reader r(file.get(), what);
  for (const char* required : {"grasps/transforms", "object/file"}) {
    if (!r.exists(required)) {
      throw InputError(what + ": no " + required + "; not an ACRONYM-style grasp file");
    }
  }
  AcronymFile f;
  f.object_file = r.string("object/file");
  f.transforms = r.matrices("grasps/transforms", max_grasps);
  const std::size_t n = f.transforms.size();
  const auto scalar = [&](const char* name, double& out) {
    if (r.exists(name)) out = r.doubles(name, 1)[0];
  };
  scalar("object/scale", f.object_scale);
  scalar("object/mass", f.object_mass);
  scalar("object/volume", f.object_volume);
  scalar("object/density", f.object_density);
  if (!(f.object_scale > 0) || !std::isfinite(f.object_scale)) {
    throw InputError(what + ": object/scale must be a positive number");
  }
  if (r.exists("object/com")) {
    const auto v = r.doubles("object/com", 3);
    f.object_com = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  if (r.exists("object/inertia")) {
    const auto v = r.doubles("object/inertia", 9);
    f.object_inertia = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
  }
  if (r.exists("object/hash")) f.object_hash = r.string("object/hash");
  if (r.exists("gripper/type")) f.gripper = r.string("gripper/type");
  if (r.exists("grasps/qualities/pickplan/epsilon")) {
    f.epsilon = r.doubles("grasps/qualities/pickplan/epsilon", n);
  }
  if (r.exists("grasps/qualities/pickplan/volume")) {
    f.volume = r.doubles("grasps/qualities/pickplan/volume", n);
  }
  if (r.exists("grasps/qualities/pickplan/force_closure")) {
    f.force_closure = r.read<int>("grasps/qualities/pickplan/force_closure", n, H5T_NATIVE_INT);
  }
  if (r.exists("grasps/qualities/flex/object_in_gripper")) {
    f.object_in_gripper = r.doubles("grasps/qualities/flex/object_in_gripper", n);
  }
  if (r.exists("grasps/pickplan/tcp_transforms")) {
    f.tcp_transforms = r.matrices("grasps/pickplan/tcp_transforms", max_grasps);
    if (f.tcp_transforms.size() != n) {
      throw InputError(what + ": grasps/pickplan/tcp_transforms holds " +
                       std::to_string(f.tcp_transforms.size()) + " grasps, transforms " +
                       std::to_string(n));
    }
  }
  if (r.exists("grasps/pickplan/ids")) {
    f.ids = r.read<std::int64_t>("grasps/pickplan/ids", n, H5T_NATIVE_INT64);
  }
  return f;
}

}  // namespace pickplan::db
