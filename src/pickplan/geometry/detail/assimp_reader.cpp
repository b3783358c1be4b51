// Reads every non-STL format through assimp: triangulates polygons, applies the node
// hierarchy's transforms (instanced meshes appear once per instance), skips points/lines.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/readers.hpp"

namespace pickplan::geometry::detail {
namespace {

void configure(Assimp::Importer& imp) {
  imp.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                         aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                             aiComponent_COLORS | aiComponent_TEXCOORDS |
                             aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                             aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS |
                             aiComponent_MATERIALS);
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

RawMesh read_with_assimp(const std::string& path, std::span<const std::uint8_t> bytes,
                         std::string_view ext, std::string_view name) {
  const std::string nm(name);
  Assimp::Importer imp;
  configure(imp);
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
    throw InputError(nm + ": the file holds no complete mesh (only materials, cameras or "
                          "animation?)");
  }
  RawMesh raw;
  raw.format = lower(ext);
  Collector col{scene, &raw};
  try {
    col.visit(scene->mRootNode, aiMatrix4x4(), 0);
  } catch (const InputError& e) {
    throw InputError(nm + ": " + e.what());
  }
  raw.indexed = !(col.corners > 0 && col.fresh_corners == col.corners);
  const std::string e = raw.format;
  raw.has_unit = (e == "dae" || e == "gltf" || e == "glb");
  if (raw.ignored_primitives > 0) {
    raw.warnings.push_back("skipped " + std::to_string(raw.ignored_primitives) +
                           " point/line primitive(s); only triangles are used");
  }
  return raw;
}

}  // namespace pickplan::geometry::detail
