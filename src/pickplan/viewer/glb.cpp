#include "pickplan/viewer/glb.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "pickplan/core/error.hpp"

namespace pickplan::viewer {

using nlohmann::json;

namespace {

constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr std::uint32_t kMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kJsonChunk = 0x4E4F534A, kBinChunk = 0x004E4942;

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::uint32_t get_u32(std::string_view s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

void pad_to_4(std::string& s, char with) {
  while (s.size() % 4 != 0) s.push_back(with);
}

json vec_min_max(const std::vector<float>& v, int width) {
  std::vector<float> lo(width, std::numeric_limits<float>::infinity());
  std::vector<float> hi(width, -std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto k = i % static_cast<std::size_t>(width);
    lo[k] = std::min(lo[k], v[i]);
    hi[k] = std::max(hi[k], v[i]);
  }
  return {{"min", lo}, {"max", hi}};
}

bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

int GltfBuilder::add_accessor(const void* data, std::size_t bytes, std::size_t count,
                              int component_type, const char* type, int target,
                              const json& min_max) {
  pad_to_4(bin_, '\0');
  json view = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", bytes}};
  if (target != 0) view["target"] = target;
  bin_.append(static_cast<const char*>(data), bytes);
  buffer_views_.push_back(view);
  json a = {{"bufferView", buffer_views_.size() - 1},
            {"componentType", component_type},
            {"count", count},
            {"type", type}};
  if (!min_max.is_null()) a.update(min_max);
  accessors_.push_back(a);
  return static_cast<int>(accessors_.size()) - 1;
}

int GltfBuilder::add_material(const MaterialSpec& m) {
  json j = {{"name", m.name},
            {"pbrMetallicRoughness",
             {{"baseColorFactor", m.rgba},
              {"metallicFactor", m.metallic},
              {"roughnessFactor", m.roughness}}}};
  if (m.blend) j["alphaMode"] = "BLEND";
  if (m.double_sided) j["doubleSided"] = true;
  if (m.unlit) {
    j["extensions"] = {{"KHR_materials_unlit", json::object()}};
    uses_unlit_ = true;
  }
  materials_.push_back(j);
  return static_cast<int>(materials_.size()) - 1;
}

int GltfBuilder::add_mesh(const std::string& name, const MeshArrays& a, int material) {
  const std::size_t n = a.num_vertices();
  if (a.positions.size() != 3 * n || a.normals.size() != a.positions.size() ||
      a.indices.size() % 3 != 0 || a.indices.empty())
    throw InputError(name +
                     ": a mesh needs xyz positions, one normal per vertex and whole "
                     "triangles (got " +
                     std::to_string(a.positions.size()) + " position and " +
                     std::to_string(a.normals.size()) + " normal floats, " +
                     std::to_string(a.indices.size()) + " indices)");
  for (auto i : a.indices)
    if (i >= n)
      throw InputError(name + ": triangle index " + std::to_string(i) + " is past the " +
                       std::to_string(n) + " vertices");
  if (!all_finite(a.positions) || !all_finite(a.normals))
    throw InputError(name + ": a vertex or normal is NaN or infinite");
  if (material < 0 || material >= static_cast<int>(materials_.size()))
    throw InputError(name + ": material " + std::to_string(material) + " does not exist");
  const int pos = add_accessor(a.positions.data(), a.positions.size() * 4, n, kFloat, "VEC3",
                               kArrayBuffer, vec_min_max(a.positions, 3));
  const int nor = add_accessor(a.normals.data(), a.normals.size() * 4, n, kFloat, "VEC3",
                               kArrayBuffer, nullptr);
  const int idx = add_accessor(a.indices.data(), a.indices.size() * 4, a.indices.size(),
                               kUnsignedInt, "SCALAR", kElementArrayBuffer, nullptr);
  meshes_.push_back(
      {{"name", name},
       {"primitives", json::array({{{"attributes", {{"POSITION", pos}, {"NORMAL", nor}}},
                                    {"indices", idx},
                                    {"material", material},
                                    {"mode", 4}}})}});
  return static_cast<int>(meshes_.size()) - 1;
}

int GltfBuilder::add_mesh_variant(int mesh, int material) {
  if (mesh < 0 || mesh >= static_cast<int>(meshes_.size()) || material < 0 ||
      material >= static_cast<int>(materials_.size()))
    throw InputError("glTF mesh variant: mesh " + std::to_string(mesh) + " or material " +
                     std::to_string(material) + " does not exist");
  json m = meshes_[static_cast<std::size_t>(mesh)];
  m["primitives"][0]["material"] = material;
  meshes_.push_back(m);
  return static_cast<int>(meshes_.size()) - 1;
}

int GltfBuilder::add_node(const NodeSpec& n) {
  const double qn = std::hypot(std::hypot(n.rotation[0], n.rotation[1]),
                               std::hypot(n.rotation[2], n.rotation[3]));
  if (!(std::abs(qn - 1) < 1e-6) ||
      !std::isfinite(n.translation[0] + n.translation[1] + n.translation[2]))
    throw InputError(n.name + ": a glTF node needs a finite translation and a unit rotation");
  json j = {{"name", n.name}};
  if (n.mesh >= 0) j["mesh"] = n.mesh;
  if (n.translation != std::array<double, 3>{0, 0, 0}) j["translation"] = n.translation;
  if (n.rotation != std::array<double, 4>{0, 0, 0, 1}) j["rotation"] = n.rotation;
  if (!n.extras.is_null()) j["extras"] = n.extras;
  nodes_.push_back(j);
  has_parent_.push_back(false);
  return static_cast<int>(nodes_.size()) - 1;
}

void GltfBuilder::add_child(int parent, int child) {
  if (parent < 0 || child < 0 || parent >= static_cast<int>(nodes_.size()) ||
      child >= static_cast<int>(nodes_.size()) || parent == child ||
      has_parent_[static_cast<std::size_t>(child)])
    throw InputError("glTF node " + std::to_string(child) + " cannot become a child of node " +
                     std::to_string(parent));
  auto& p = nodes_[static_cast<std::size_t>(parent)];
  if (!p.contains("children")) p["children"] = json::array();
  p["children"].push_back(child);
  has_parent_[static_cast<std::size_t>(child)] = true;
}

void GltfBuilder::add_root(int node) { roots_.push_back(node); }

void GltfBuilder::add_animation(const std::string& name, const std::vector<NodeTrack>& tracks) {
  json samplers = json::array(), channels = json::array();
  for (const auto& t : tracks) {
    if (t.times.empty() || t.translations.size() != t.times.size() ||
        t.rotations.size() != t.times.size() || t.node < 0 ||
        t.node >= static_cast<int>(nodes_.size()))
      throw InputError(name +
                       ": an animation track needs a node and one translation and "
                       "rotation per time");
    const int in = add_accessor(t.times.data(), t.times.size() * 4, t.times.size(), kFloat,
                                "SCALAR", 0, vec_min_max(t.times, 1));
    const int tr = add_accessor(t.translations.data(), t.translations.size() * 12,
                                t.translations.size(), kFloat, "VEC3", 0, nullptr);
    const int ro = add_accessor(t.rotations.data(), t.rotations.size() * 16, t.rotations.size(),
                                kFloat, "VEC4", 0, nullptr);
    for (auto [out, path] : {std::pair{tr, "translation"}, std::pair{ro, "rotation"}}) {
      samplers.push_back({{"input", in}, {"output", out}, {"interpolation", "LINEAR"}});
      channels.push_back(
          {{"sampler", samplers.size() - 1}, {"target", {{"node", t.node}, {"path", path}}}});
    }
  }
  animations_.push_back({{"name", name}, {"samplers", samplers}, {"channels", channels}});
}

json GltfBuilder::gltf_json() const {
  nlohmann::json roots = nlohmann::json::array();
  if (!roots_.empty()) {
    for (int r : roots_) roots.push_back(r);
  } else {
    for (std::size_t i = 0; i < nodes_.size(); ++i)
      if (!has_parent_[i]) roots.push_back(i);
  }
  nlohmann::json scene = {{"nodes", roots}};
  if (!scene_extras_.is_null()) scene["extras"] = scene_extras_;
  nlohmann::json j = {{"asset", {{"version", "2.0"}, {"generator", "pickplan view"}}},
                      {"scene", 0},
                      {"scenes", nlohmann::json::array({scene})},
                      {"nodes", nodes_}};
  if (!meshes_.empty()) j["meshes"] = meshes_;
  if (!materials_.empty()) j["materials"] = materials_;
  if (!accessors_.empty()) {
    j["accessors"] = accessors_;
    j["bufferViews"] = buffer_views_;
    std::size_t padded = bin_.size();
    while (padded % 4 != 0) ++padded;
    j["buffers"] = nlohmann::json::array({{{"byteLength", padded}}});
  }
  if (!animations_.empty()) j["animations"] = animations_;
  if (uses_unlit_) j["extensionsUsed"] = nlohmann::json::array({"KHR_materials_unlit"});
  return j;
}

std::string GltfBuilder::glb() const {
  std::string text = gltf_json().dump();
  pad_to_4(text, ' ');
  std::string bin = bin_;
  pad_to_4(bin, '\0');
  const std::size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size());
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw InputError("the scene is too large for one GLB file (" + std::to_string(total) +
                     " bytes; at most 4 GiB)");
  std::string out;
  out.reserve(total);
  put_u32(out, kMagic);
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(total));
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  put_u32(out, kJsonChunk);
  out += text;
  if (!bin.empty()) {
    put_u32(out, static_cast<std::uint32_t>(bin.size()));
    put_u32(out, kBinChunk);
    out += bin;
  }
  return out;
}

ParsedGlb parse_glb(std::string_view s, std::string_view name) {
  const std::string where(name);
  if (s.size() < 20 || get_u32(s, 0) != kMagic)
    throw InputError(where + ": not a GLB file (no 'glTF' magic)");
  if (get_u32(s, 4) != 2)
    throw InputError(where + ": GLB version " + std::to_string(get_u32(s, 4)) + ", expected 2");
  if (get_u32(s, 8) != s.size())
    throw InputError(where + ": the header says " + std::to_string(get_u32(s, 8)) +
                     " bytes, the file has " + std::to_string(s.size()));
  ParsedGlb out;
  std::size_t at = 12;
  for (int chunk = 0; at < s.size(); ++chunk) {
    if (at + 8 > s.size())
      throw InputError(where + ": truncated chunk header at " + std::to_string(at));
    const std::uint32_t len = get_u32(s, at), type = get_u32(s, at + 4);
    if (len % 4 != 0 || at + 8 + len > s.size())
      throw InputError(where + ": chunk " + std::to_string(chunk) + " has length " +
                       std::to_string(len) + " (not a multiple of 4, or past the end)");
    const std::string_view body = s.substr(at + 8, len);
    if (chunk == 0 && type != kJsonChunk) throw InputError(where + ": the first chunk is not JSON");
    if (chunk == 0) {
      try {
        out.gltf = nlohmann::json::parse(body);
      } catch (const nlohmann::json::exception& e) {
        throw InputError(where + ": the JSON chunk does not parse (" + e.what() + ")");
      }
    } else if (chunk == 1 && type == kBinChunk) {
      out.bin = std::string(body);
    } else if (chunk == 1) {
      throw InputError(where + ": the second chunk is not BIN");
    }
    at += 8 + len;
  }
  return out;
}

namespace {

struct AccessorBytes {
  const char* data = nullptr;
  std::size_t count = 0;
  int width = 1;
};

AccessorBytes accessor_bytes(const ParsedGlb& g, int index, int component) {
  try {
    const auto& a = g.gltf.at("accessors").at(static_cast<std::size_t>(index));
    const auto& v = g.gltf.at("bufferViews").at(a.at("bufferView").get<std::size_t>());
    const std::string type = a.at("type");
    const int width = type == "SCALAR" ? 1 : type == "VEC2" ? 2 : type == "VEC3" ? 3 : 4;
    const std::size_t count = a.at("count"), offset = v.value("byteOffset", 0u);
    if (a.at("componentType") != component || offset + count * width * 4 > g.bin.size() ||
        count * width * 4 > v.at("byteLength").get<std::size_t>())
      throw InputError("GLB accessor " + std::to_string(index) + ": wrong type or past its view");
    return {g.bin.data() + offset, count, width};
  } catch (const nlohmann::json::exception& e) {
    throw InputError("GLB accessor " + std::to_string(index) + ": " + e.what());
  }
}

}  // namespace

std::vector<std::vector<float>> read_float_accessor(const ParsedGlb& g, int index) {
  const auto a = accessor_bytes(g, index, kFloat);
  std::vector<std::vector<float>> out(a.count, std::vector<float>(a.width));
  for (std::size_t i = 0; i < a.count; ++i)
    std::memcpy(out[i].data(), a.data + 4 * a.width * i, 4 * a.width);
  return out;
}

std::vector<std::uint32_t> read_index_accessor(const ParsedGlb& g, int index) {
  const auto a = accessor_bytes(g, index, kUnsignedInt);
  std::vector<std::uint32_t> out(a.count);
  std::memcpy(out.data(), a.data, 4 * a.count);
  return out;
}

std::string base64(std::string_view in) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const std::uint32_t v = (static_cast<unsigned char>(in[i]) << 16) |
                            (static_cast<unsigned char>(in[i + 1]) << 8) |
                            static_cast<unsigned char>(in[i + 2]);
    for (int k = 3; k >= 0; --k) out.push_back(kAlphabet[(v >> (6 * k)) & 63]);
  }
  if (i < in.size()) {
    std::uint32_t v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace pickplan::viewer
