// Reads the formats pickplan has no reader of its own for (all but STL, OFF and 3MF)
// through assimp: triangulates polygons, applies the node hierarchy's transforms (instanced
// meshes appear once per instance), skips points/lines.
#include <assimp/DefaultIOSystem.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/geometry/detail/readers.hpp"

namespace pickplan::geometry::detail {
namespace {

void configure(Assimp::Importer& imp) {
  imp.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                         aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                             aiComponent_COLORS | aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS |
                             aiComponent_ANIMATIONS | aiComponent_TEXTURES | aiComponent_LIGHTS |
                             aiComponent_CAMERAS | aiComponent_MATERIALS);
}

constexpr unsigned kFlags =
    aiProcess_RemoveComponent | aiProcess_Triangulate | aiProcess_ValidateDataStructure;

struct Collector {
  const aiScene* scene;
  RawMesh* out;
  std::size_t fresh_corners = 0;  // corners whose index is each face's running counter
  std::size_t corners = 0;
  int depth_limit = 256;

  void add_mesh(const aiMesh* mesh, const aiMatrix4x4& T) {
    const auto base = static_cast<std::uint32_t>(out->vertices.size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D p = T * mesh->mVertices[i];
      out->vertices.emplace_back(p.x, p.y, p.z);
    }
    unsigned running = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) {
        ++out->ignored_primitives;
        running += face.mNumIndices;
        continue;
      }
      Tri t{};
      for (int k = 0; k < 3; ++k) {
        const unsigned idx = face.mIndices[k];
        if (idx >= mesh->mNumVertices) {
          throw InputError("face " + std::to_string(f) + " of mesh '" + mesh->mName.C_Str() +
                           "' refers to vertex " + std::to_string(idx) + " of " +
                           std::to_string(mesh->mNumVertices));
        }
        if (idx == running) ++fresh_corners;
        ++running;
        ++corners;
        t[k] = base + idx;
      }
      out->triangles.push_back(t);
    }
  }

  void visit(const aiNode* node, const aiMatrix4x4& parent, int depth) {
    if (node == nullptr) return;
    if (depth > depth_limit) throw InputError("node hierarchy deeper than 256 levels");
    const aiMatrix4x4 T = parent * node->mTransformation;
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      const unsigned m = node->mMeshes[i];
      if (m < scene->mNumMeshes && scene->mMeshes[m] != nullptr) add_mesh(scene->mMeshes[m], T);
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) visit(node->mChildren[c], T, depth + 1);
  }
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

}  // namespace

bool assimp_supports(std::string_view ext) {
  Assimp::Importer imp;
  return imp.IsExtensionSupported("." + lower(ext));
}

namespace {

bool needs_probe(const std::string& ext) { return ext == "3mf" || ext == "dae" || ext == "ply"; }

// Opens only regular files of at most kMaxInputFileBytes, so that a side file (an OBJ's
// material library, a glTF buffer) that is /dev/zero, a FIFO or a huge sparse file fails to
// open instead of filling memory or blocking. Exists() too: assimp's own opens the file
// with fopen, which blocks on a FIFO.
class BoundedIOSystem : public Assimp::DefaultIOSystem {
 public:
  bool Exists(const char* file) const override {
    return file != nullptr &&
           try_check_regular_file(file, kMaxInputFileBytes).problem == FileProblem::kNone;
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (!Exists(file)) return nullptr;
    return Assimp::DefaultIOSystem::Open(file, mode);
  }
};

RawMesh read_in_process(const std::string& path, std::span<const std::uint8_t> bytes,
                        std::string_view ext, std::string_view name) {
  const std::string nm(name);
  RawMesh raw;
  raw.format = lower(ext);
  if (needs_probe(raw.format)) {
    if (!path.empty()) {
      const std::string content = read_regular_file(path, "mesh");
      probe_file({reinterpret_cast<const std::uint8_t*>(content.data()), content.size()},
                 raw.format, name, raw);
    } else {
      probe_file(bytes, raw.format, name, raw);
    }
  } else {
    probe_file({}, raw.format, name, raw);
  }
  Assimp::Importer imp;
  configure(imp);
  imp.SetIOHandler(new BoundedIOSystem);  // the importer owns it
  const aiScene* scene = nullptr;
  if (!path.empty()) {
    scene = imp.ReadFile(path, kFlags);
  } else {
    if (bytes.empty()) throw InputError(nm + ": the file is empty");
    const std::string hint = lower(ext);
    scene = imp.ReadFileFromMemory(bytes.data(), bytes.size(), kFlags, hint.c_str());
  }
  if (scene == nullptr) {
    std::string why = imp.GetErrorString();
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    if (why.empty()) why = "unknown reason";
    throw InputError(nm + ": cannot read as ." + lower(ext) + ": " + why);
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mRootNode == nullptr) {
    throw InputError(nm +
                     ": the file holds no complete mesh (only materials, cameras or "
                     "animation?)");
  }
  Collector col{scene, &raw};
  try {
    col.visit(scene->mRootNode, aiMatrix4x4(), 0);
  } catch (const InputError& e) {
    throw InputError(nm + ": " + e.what());
  }
  raw.indexed = !(col.corners > 0 && col.fresh_corners == col.corners);
  // assimp scales COLLADA by its <unit meter>; the raw mesh stays in file units.
  if (raw.format == "dae" && raw.unit_metres > 0 && raw.unit_metres != 1.0) {
    for (auto& v : raw.vertices) v /= raw.unit_metres;
  }
  if (raw.ignored_primitives > 0) {
    raw.warnings.push_back("skipped " + std::to_string(raw.ignored_primitives) +
                           " point/line primitive(s); only triangles are used");
  }
  return raw;
}

}  // namespace

// --- Isolation -----------------------------------------------------------------------------
// assimp aborts (ai_assert) or crashes on some malformed files, which would take the whole
// process down. So the import runs in a forked child that sends the triangles back through
// a pipe; a crash or a hang of the child becomes an InputError in the parent.
namespace {

class Writer {
 public:
  explicit Writer(std::string& out) : out_(out) {}
  template <class T>
  void pod(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    out_.append(s);
  }

 private:
  std::string& out_;
};

class Reader {
 public:
  explicit Reader(const std::string& in) : in_(in) {}
  template <class T>
  T pod() {
    if (pos_ + sizeof(T) > in_.size()) throw std::runtime_error("short message");
    T v;
    std::memcpy(&v, in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (n > in_.size() - pos_) throw std::runtime_error("short message");
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }

 private:
  const std::string& in_;
  std::size_t pos_ = 0;
};

std::string serialize(const RawMesh& m) {
  std::string out;
  Writer w(out);
  w.pod<std::uint8_t>(0);
  w.str(m.format);
  w.pod<std::uint8_t>(m.indexed);
  w.pod(m.unit_metres);
  w.str(m.unit_declared);
  w.pod<std::uint64_t>(m.ignored_primitives);
  w.pod<std::uint64_t>(m.warnings.size());
  for (const auto& s : m.warnings) w.str(s);
  w.pod<std::uint64_t>(m.vertices.size());
  for (const auto& v : m.vertices) {
    w.pod(v.x());
    w.pod(v.y());
    w.pod(v.z());
  }
  w.pod<std::uint64_t>(m.triangles.size());
  out.append(reinterpret_cast<const char*>(m.triangles.data()), m.triangles.size() * sizeof(Tri));
  return out;
}

RawMesh deserialize(const std::string& in, const std::string& name) {
  Reader r(in);
  const auto status = r.pod<std::uint8_t>();
  if (status == 1) throw InputError(r.str());
  if (status != 0) throw std::runtime_error("bad status");
  RawMesh m;
  m.format = r.str();
  m.indexed = r.pod<std::uint8_t>() != 0;
  m.unit_metres = r.pod<double>();
  m.unit_declared = r.str();
  m.ignored_primitives = r.pod<std::uint64_t>();
  const auto nw = r.pod<std::uint64_t>();
  for (std::uint64_t i = 0; i < nw && i < 1000; ++i) m.warnings.push_back(r.str());
  const auto nv = r.pod<std::uint64_t>();
  if (nv > in.size() / 24) throw std::runtime_error("short message");
  m.vertices.resize(nv);
  for (auto& v : m.vertices) {
    const double x = r.pod<double>(), y = r.pod<double>(), z = r.pod<double>();
    v = Vec3(x, y, z);
  }
  const auto nt = r.pod<std::uint64_t>();
  if (nt > in.size() / sizeof(Tri)) throw std::runtime_error("short message");
  m.triangles.resize(nt);
  for (auto& t : m.triangles) t = r.pod<Tri>();
  (void)name;
  return m;
}

void write_all(int fd, const std::string& data) {
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;
    }
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace

RawMesh read_with_assimp(const std::string& path, std::span<const std::uint8_t> bytes,
                         std::string_view ext, std::string_view name, const LoadLimits& limits) {
  const std::string nm(name);
  int fds[2];
  if (::pipe(fds) != 0) return read_in_process(path, bytes, ext, name);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return read_in_process(path, bytes, ext, name);
  }
  if (pid == 0) {  // child: import, send, exit without running destructors or atexit hooks
    ::close(fds[0]);
    // Die of a crash plainly: no inherited crash handlers (sanitizers, libFuzzer, a host
    // application's) may run in the child; the parent reports the signal.
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::signal(sig, SIG_DFL);
    // Die with the parent: an importer stuck in a loop must not outlive it.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(1);
    std::string msg;
    try {
      msg = serialize(read_in_process(path, bytes, ext, name));
    } catch (const InputError& e) {
      Writer w(msg);
      w.pod<std::uint8_t>(1);
      w.str(e.what());
    } catch (const std::exception& e) {
      Writer w(msg);
      w.pod<std::uint8_t>(1);
      w.str(nm + ": the importer failed: " + e.what());
    }
    write_all(fds[1], msg);
    ::close(fds[1]);
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string data;
  const Deadline own(limits.budget_s);
  bool timed_out = false, caller_out = false;
  double next_progress_s = 0.25;
  char buf[1 << 16];
  for (;;) {
    // Wake for whichever comes first: the file's budget, the caller's, the next progress call.
    const double left = std::min(own.remaining_s(), limits.deadline.remaining_s());
    if (left <= 0) {
      timed_out = own.expired();
      caller_out = !timed_out;
      break;
    }
    double wait_s = left;
    if (limits.progress) {
      const double t = own.elapsed_s();
      if (t >= next_progress_s) {
        limits.progress(t);
        next_progress_s = t + 0.25;
      }
      wait_s = std::min(wait_s, next_progress_s - t);
    }
    const int wait_ms =
        std::isfinite(wait_s) ? static_cast<int>(std::min(wait_s * 1000.0 + 1.0, 1e9)) : -1;
    pollfd p{fds[0], POLLIN, 0};
    const int pr = ::poll(&p, 1, wait_ms);
    if (pr < 0 && errno == EINTR) continue;
    if (pr == 0) continue;  // a limit or the next progress call is due: the loop's top decides
    const ssize_t n = ::read(fds[0], buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    data.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out || caller_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) throw InputError(over_budget_message(nm, limits.budget_s));
  if (caller_out) caller_budget_ran_out(nm, own.elapsed_s());
  if (WIFSIGNALED(status)) {
    throw InputError(nm + ": the ." + std::string(ext) +
                     " importer (assimp) crashed on this file "
                     "(signal " +
                     std::to_string(WTERMSIG(status)) +
                     "): the file is malformed; re-export it, or convert it to STL/OBJ");
  }
  try {
    return deserialize(data, nm);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception&) {
    throw InputError(nm + ": the ." + std::string(ext) +
                     " importer (assimp) stopped without a result: the file is malformed");
  }
}

}  // namespace pickplan::geometry::detail
