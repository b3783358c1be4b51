#pragma once
// glTF 2.0 binary (GLB) writing and reading: meshes (positions, normals, triangle indices),
// PBR or unlit materials, a node tree with names and `extras`, linear animations of node
// translation and rotation. Only what the viewer needs; the format is Khronos' glTF 2.0.
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace pickplan::viewer {

/// One triangle list: xyz per vertex, a unit normal per vertex, three indices per triangle.
struct MeshArrays {
  std::vector<float> positions;
  std::vector<float> normals;
  std::vector<std::uint32_t> indices;
  std::size_t num_vertices() const { return positions.size() / 3; }
};

struct MaterialSpec {
  std::string name;
  std::array<float, 4> rgba{0.8f, 0.8f, 0.8f, 1.f};  ///< linear RGB + alpha (glTF factors)
  bool unlit = false;  ///< KHR_materials_unlit: the colour as is, no lighting
  bool blend = false;  ///< alphaMode BLEND (else OPAQUE)
  bool double_sided = false;
  float metallic = 0.f, roughness = 0.7f;
};

struct NodeSpec {
  std::string name;
  int mesh = -1;  ///< -1: no mesh
  std::array<double, 3> translation{0, 0, 0};
  std::array<double, 4> rotation{0, 0, 0, 1};  ///< unit quaternion x, y, z, w
  nlohmann::json extras;                       ///< null: none
};

/// A node's pose over time: times (s, increasing), then one translation and one rotation
/// (x, y, z, w) per time.
struct NodeTrack {
  int node = -1;
  std::vector<float> times;
  std::vector<std::array<float, 3>> translations;
  std::vector<std::array<float, 4>> rotations;
};

/// Builds one glTF document with one scene; `glb()` writes it.
class GltfBuilder {
 public:
  int add_material(const MaterialSpec& m);
  /// Adds the arrays (checked: sizes, index range, finite numbers; InputError naming `name`)
  /// and a mesh drawing them with `material`.
  int add_mesh(const std::string& name, const MeshArrays& arrays, int material);
  /// Another mesh drawing the arrays of `mesh` with another material (no new data).
  int add_mesh_variant(int mesh, int material);
  int add_node(const NodeSpec& n);
  void add_child(int parent, int child);
  /// Nodes at the scene's top (every node without a parent is one unless this is called).
  void add_root(int node);
  void set_scene_extras(const nlohmann::json& extras) { scene_extras_ = extras; }
  void add_animation(const std::string& name, const std::vector<NodeTrack>& tracks);
  std::size_t num_nodes() const { return nodes_.size(); }
  /// The whole document as GLB bytes: 12-byte header, JSON chunk, BIN chunk (each padded to
  /// 4 bytes).
  std::string glb() const;
  /// The JSON chunk alone (buffer 0 is the BIN chunk).
  nlohmann::json gltf_json() const;

 private:
  int add_accessor(const void* data, std::size_t bytes, std::size_t count, int component_type,
                   const char* type, int target, const nlohmann::json& min_max);
  std::string bin_;
  nlohmann::json buffer_views_ = nlohmann::json::array();
  nlohmann::json accessors_ = nlohmann::json::array();
  nlohmann::json materials_ = nlohmann::json::array();
  nlohmann::json meshes_ = nlohmann::json::array();
  nlohmann::json nodes_ = nlohmann::json::array();
  nlohmann::json animations_ = nlohmann::json::array();
  std::vector<int> roots_;
  std::vector<bool> has_parent_;
  nlohmann::json scene_extras_;
  bool uses_unlit_ = false;
};

/// A GLB file split into its parts.
struct ParsedGlb {
  nlohmann::json gltf;
  std::string bin;
};
/// Reads GLB bytes: checks the magic, version 2, the total length, chunk types, lengths and
/// alignment. InputError naming `name` and what is wrong.
ParsedGlb parse_glb(std::string_view bytes, std::string_view name = "GLB");

/// The floats of accessor `index` (FLOAT components), one vector per element.
std::vector<std::vector<float>> read_float_accessor(const ParsedGlb& g, int index);
/// The indices of accessor `index` (UNSIGNED_INT scalars).
std::vector<std::uint32_t> read_index_accessor(const ParsedGlb& g, int index);

/// RFC 4648 base64 of `bytes` (for GLBs embedded in a page).
std::string base64(std::string_view bytes);

}  // namespace pickplan::viewer
