#include "facelight/render/mesh_import.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <fstream>

namespace facelight::mesh {

Result<Mesh> importMesh(const std::filesystem::path& path, bool upAxisY) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return makeError("model '" + path.string() + "': no such file");
  Assimp::Importer importer;
  // Points and lines are dropped (nothing to shade); degenerate triangles removed.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
                         aiProcess_PreTransformVertices | aiProcess_SortByPType | aiProcess_FindDegenerates |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (scene == nullptr || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0)
    return makeError("model '" + path.string() + "': assimp: " + importer.GetErrorString());
  Mesh out;
  out.name = path.stem().string();
  bool albedoSet = false;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* am = scene->mMeshes[mi];
    if ((am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0 || am->mNormals == nullptr) continue;
    const auto base = static_cast<std::uint32_t>(out.positions.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      Vec3f p(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
      Vec3f n(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
      if (upAxisY) {
        p = Vec3f(p.x(), -p.z(), p.y());
        n = Vec3f(n.x(), -n.z(), n.y());
      }
      const float len = n.norm();
      out.positions.push_back(p);
      out.normals.push_back(len > 1e-20f && std::isfinite(len) ? Vec3f(n / len) : Vec3f(0, 0, 1));
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) out.indices.push_back(base + face.mIndices[k]);
    }
    if (!albedoSet && am->mMaterialIndex < scene->mNumMaterials) {
      aiColor4D c;
      if (scene->mMaterials[am->mMaterialIndex]->Get(AI_MATKEY_COLOR_DIFFUSE, c) == aiReturn_SUCCESS) {
        out.albedo = Vec3f(std::clamp(c.r, 0.0f, 1.0f), std::clamp(c.g, 0.0f, 1.0f), std::clamp(c.b, 0.0f, 1.0f));
        albedoSet = true;
      }
    }
  }
  if (out.indices.empty()) return makeError("model '" + path.string() + "': contains no triangles");
  if (Status s = validate(out); !s) return s.error();
  return out;
}

Status writeObj(const Mesh& m, const std::filesystem::path& path) {
  std::ofstream f(path);
  if (!f) return makeError("'" + path.string() + "': cannot open for writing");
  f << "# facelight procedural model '" << m.name << "', metres, z up\n";
  for (const auto& p : m.positions) f << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  for (const auto& n : m.normals) f << "vn " << n.x() << ' ' << n.y() << ' ' << n.z() << '\n';
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    f << 'f';
    for (int k = 0; k < 3; ++k) f << ' ' << m.indices[t + k] + 1 << "//" << m.indices[t + k] + 1;
    f << '\n';
  }
  f.flush();
  if (!f) return makeError("'" + path.string() + "': write failed");
  return {};
}

}  // namespace facelight::mesh
