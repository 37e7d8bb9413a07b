#include "facelight/render/scan_import.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

namespace facelight::mesh {

Result<Unit> unitFromString(std::string_view s) {
  if (s == "m") return Unit::Metre;
  if (s == "cm") return Unit::Centimetre;
  if (s == "mm") return Unit::Millimetre;
  return makeError("unit '" + std::string(s) + "': expected m, cm or mm");
}
std::string_view toString(Unit u) {
  switch (u) {
    case Unit::Metre: return "m";
    case Unit::Centimetre: return "cm";
    case Unit::Millimetre: return "mm";
  }
  return "?";
}
double metresPer(Unit u) {
  switch (u) {
    case Unit::Metre: return 1.0;
    case Unit::Centimetre: return 0.01;
    case Unit::Millimetre: return 0.001;
  }
  return 1.0;
}
Result<UpAxis> upAxisFromString(std::string_view s) {
  if (s == "auto") return UpAxis::Auto;
  if (s == "y") return UpAxis::Y;
  if (s == "z") return UpAxis::Z;
  return makeError("up axis '" + std::string(s) + "': expected auto, y or z");
}
std::string_view toString(ColourSource c) {
  switch (c) {
    case ColourSource::Texture: return "texture";
    case ColourSource::VertexColours: return "vertex colours";
    case ColourSource::Uniform: return "uniform albedo";
  }
  return "?";
}

namespace {

struct PosKey {
  std::uint32_t x, y, z;
  bool operator==(const PosKey&) const = default;
};
struct PosHash {
  std::size_t operator()(const PosKey& k) const {
    std::uint64_t h = k.x * 0x9e3779b97f4a7c15ULL;
    h ^= (k.y + 0x632be59bd9b4e019ULL + (h << 6) + (h >> 2));
    h ^= (k.z + 0x85ebca6b2ae35a3dULL + (h << 6) + (h >> 2));
    return static_cast<std::size_t>(h * 0xff51afd7ed558ccdULL);
  }
};
PosKey keyOf(const Vec3f& p) {
  PosKey k{};
  // +0.0f folds −0 into +0 (the same point).
  const float x = p.x() + 0.0f, y = p.y() + 0.0f, z = p.z() + 0.0f;
  std::memcpy(&k.x, &x, 4);
  std::memcpy(&k.y, &y, 4);
  std::memcpy(&k.z, &z, 4);
  return k;
}

/// One id per distinct position.
std::vector<std::uint32_t> weldIds(const std::vector<Vec3f>& positions, std::size_t* distinct = nullptr) {
  std::unordered_map<PosKey, std::uint32_t, PosHash> ids;
  ids.reserve(positions.size());
  std::vector<std::uint32_t> out(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i)
    out[i] = ids.try_emplace(keyOf(positions[i]), static_cast<std::uint32_t>(ids.size())).first->second;
  if (distinct != nullptr) *distinct = ids.size();
  return out;
}

std::string mib(std::uint64_t bytes) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f MiB", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return b;
}

/// Decodes a compressed (PNG, JPEG, ...) or raw texture into our sRGB RGB with row 0 = v = 0.
Result<TextureImage> fromMat(const cv::Mat& bgr, const std::string& what) {
  if (bgr.empty()) return makeError(what + ": could not be decoded (not an image OpenCV reads)");
  cv::Mat rgb;
  if (bgr.channels() == 1)
    cv::cvtColor(bgr, rgb, cv::COLOR_GRAY2RGB);
  else if (bgr.channels() == 4)
    cv::cvtColor(bgr, rgb, cv::COLOR_BGRA2RGB);
  else
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  if (rgb.depth() != CV_8U) rgb.convertTo(rgb, CV_8U, rgb.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
  TextureImage t;
  t.width = rgb.cols;
  t.height = rgb.rows;
  t.rgb.resize(static_cast<std::size_t>(t.width) * static_cast<std::size_t>(t.height) * 3);
  const std::size_t rowBytes = static_cast<std::size_t>(t.width) * 3;
  for (int y = 0; y < t.height; ++y)  // the picture's top row is v = 1: flipped into OpenGL's upload order
    std::memcpy(t.rgb.data() + static_cast<std::size_t>(t.height - 1 - y) * rowBytes, rgb.ptr(y), rowBytes);
  return t;
}

Result<TextureImage> loadEmbedded(const aiTexture& tex, const std::string& what) {
  if (tex.mHeight == 0) {  // compressed: mWidth bytes of a PNG/JPEG file
    cv::Mat buf(1, static_cast<int>(tex.mWidth), CV_8U, const_cast<aiTexel*>(tex.pcData));
    return fromMat(cv::imdecode(buf, cv::IMREAD_COLOR), what);
  }
  cv::Mat bgra(static_cast<int>(tex.mHeight), static_cast<int>(tex.mWidth), CV_8UC4, const_cast<aiTexel*>(tex.pcData));
  return fromMat(bgra.clone(), what);
}

bool isGltf(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e == ".glb" || e == ".gltf";
}

Vec3f clamp01(const Vec3f& c) { return c.cwiseMax(0.0f).cwiseMin(1.0f); }

}  // namespace

void computeWeldedNormals(Mesh& m) {
  std::size_t distinct = 0;
  const auto id = weldIds(m.positions, &distinct);
  std::vector<Vec3f> acc(distinct, Vec3f::Zero());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const Vec3f& a = m.positions[m.indices[t]];
    const Vec3f n = (m.positions[m.indices[t + 1]] - a).cross(m.positions[m.indices[t + 2]] - a);
    for (int k = 0; k < 3; ++k) acc[id[m.indices[t + static_cast<std::size_t>(k)]]] += n;
  }
  m.normals.resize(m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const float len = acc[id[i]].norm();
    m.normals[i] = len > 1e-30f && std::isfinite(len) ? Vec3f(acc[id[i]] / len) : Vec3f(0, 0, 1);
  }
}

EdgeCounts countEdges(const Mesh& m) {
  const auto id = weldIds(m.positions);
  std::unordered_map<std::uint64_t, std::uint32_t> uses;
  uses.reserve(m.indices.size());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      std::uint64_t a = id[m.indices[t + static_cast<std::size_t>(k)]];
      std::uint64_t b = id[m.indices[t + static_cast<std::size_t>((k + 1) % 3)]];
      if (a > b) std::swap(a, b);
      ++uses[(a << 32) | b];
    }
  }
  EdgeCounts c;
  for (const auto& [edge, n] : uses) {
    if (n == 1) ++c.border;
    if (n > 2) ++c.nonManifold;
  }
  return c;
}

Result<ScanImport> importScan(const std::filesystem::path& path, const ScanImportOptions& o) {
  const std::string who = "scan '" + path.string() + "': ";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return makeError(who + "no such file");
  ScanImport out;
  out.fileBytes = std::filesystem::file_size(path, ec);
  if (ec) return makeError(who + "cannot read its size: " + ec.message());
  if (out.fileBytes > o.maxFileBytes)
    return makeError(who + "the file is " + mib(out.fileBytes) + ", above the limit of " + mib(o.maxFileBytes) +
                     " (--max-file-mib): refused before reading it (assimp holds several times the file in memory); "
                     "raise --max-file-mib if this machine has the memory, or decimate the scan first");
  const bool gltf = isGltf(path);
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // No FindDegenerates and no GenSmoothNormals: we count and say what we drop and compute. Identical vertices are
  // joined only after the NaN count (assimp's joining maps NaN positions onto others).
  const unsigned flags =
      aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (scene == nullptr || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0)
    return makeError(who + "assimp: " + importer.GetErrorString());
  {
    std::size_t nonFinite = 0, total = 0;
    for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
      const aiMesh* am = scene->mMeshes[mi];
      for (unsigned v = 0; v < am->mNumVertices; ++v, ++total) {
        const aiVector3D& p = am->mVertices[v];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) ++nonFinite;
      }
    }
    if (nonFinite > 0)
      return makeError(who + std::to_string(nonFinite) + " of " + std::to_string(total) +
                       " vertices have non-finite (NaN or infinite) positions: refused (repair or re-export the "
                       "scan)");
  }
  scene = importer.ApplyPostProcessing(aiProcess_JoinIdenticalVertices);
  if (scene == nullptr) return makeError(who + "assimp: " + importer.GetErrorString());

  // ---- which colour: the texture of the largest textured mesh, else vertex colours, else a uniform albedo ------
  const aiMesh* textured = nullptr;
  const aiMesh* coloured = nullptr;
  aiString texRef;
  std::size_t triangleMeshes = 0;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* am = scene->mMeshes[mi];
    if ((am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) continue;
    ++triangleMeshes;
    if (am->mColors[0] != nullptr && (coloured == nullptr || am->mNumFaces > coloured->mNumFaces)) coloured = am;
    if (am->mTextureCoords[0] == nullptr || am->mMaterialIndex >= scene->mNumMaterials) continue;
    const aiMaterial* mat = scene->mMaterials[am->mMaterialIndex];
    aiString ref;
    if (mat->GetTexture(aiTextureType_BASE_COLOR, 0, &ref) != aiReturn_SUCCESS &&
        mat->GetTexture(aiTextureType_DIFFUSE, 0, &ref) != aiReturn_SUCCESS)
      continue;
    if (textured == nullptr || am->mNumFaces > textured->mNumFaces) {
      textured = am;
      texRef = ref;
    }
  }
  out.meshesInFile = triangleMeshes;
  if (triangleMeshes == 0) return makeError(who + "contains no triangles");

  Vec3f uniform(0.6f, 0.55f, 0.48f);
  bool uniformFromFile = false;
  {
    const aiMesh* biggest = nullptr;
    for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
      const aiMesh* am = scene->mMeshes[mi];
      if ((am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) != 0 &&
          (biggest == nullptr || am->mNumFaces > biggest->mNumFaces))
        biggest = am;
    }
    if (biggest != nullptr && biggest->mMaterialIndex < scene->mNumMaterials) {
      aiColor4D c;
      const aiMaterial* mat = scene->mMaterials[biggest->mMaterialIndex];
      if (mat->Get(AI_MATKEY_BASE_COLOR, c) == aiReturn_SUCCESS ||
          mat->Get(AI_MATKEY_COLOR_DIFFUSE, c) == aiReturn_SUCCESS) {
        uniform = clamp01(Vec3f(c.r, c.g, c.b));
        uniformFromFile = true;
      }
    }
  }

  out.colour = ColourSource::Uniform;
  Vec3f textureFactor(1, 1, 1);
  if (textured != nullptr) {
    out.textureName = texRef.C_Str();
    const std::string what = "texture '" + out.textureName + "'";
    Result<TextureImage> img = makeError("");
    if (const aiTexture* emb = scene->GetEmbeddedTexture(texRef.C_Str()); emb != nullptr) {
      img = loadEmbedded(*emb, what + " (embedded)");
    } else {
      std::string ref = out.textureName;
      std::replace(ref.begin(), ref.end(), '\\', '/');  // Windows exports
      const std::filesystem::path dir = path.parent_path();
      std::vector<std::filesystem::path> tries = {dir / ref, dir / std::filesystem::path(ref).filename()};
      if (std::filesystem::path(ref).is_absolute()) tries.insert(tries.begin(), std::filesystem::path(ref));
      std::filesystem::path found;
      for (const auto& t : tries) {
        if (std::filesystem::is_regular_file(t, ec)) {
          found = t;
          break;
        }
      }
      if (found.empty()) {
        img = makeError(what + " of the material is missing (looked for '" + tries.front().string() + "')");
      } else {
        img = fromMat(cv::imread(found.string(), cv::IMREAD_COLOR), what + " ('" + found.string() + "')");
      }
    }
    if (img) {
      out.texture = std::move(img.value());
      out.colour = ColourSource::Texture;
      if (gltf && textured->mMaterialIndex < scene->mNumMaterials) {
        aiColor4D c;
        if (scene->mMaterials[textured->mMaterialIndex]->Get(AI_MATKEY_BASE_COLOR, c) == aiReturn_SUCCESS)
          textureFactor = clamp01(Vec3f(c.r, c.g, c.b));
      }
    } else {
      out.notes.push_back(
          img.error().message + ": " +
          (coloured != nullptr ? "the vertex colours are used instead" : "a uniform albedo is used instead"));
    }
  }
  if (out.colour == ColourSource::Uniform && coloured != nullptr) out.colour = ColourSource::VertexColours;
  if (out.colour == ColourSource::Uniform) {
    char b[160];
    std::snprintf(b, sizeof b, "no texture and no vertex colours: a uniform albedo (%.2f, %.2f, %.2f) is used%s",
                  static_cast<double>(uniform.x()), static_cast<double>(uniform.y()), static_cast<double>(uniform.z()),
                  uniformFromFile ? " (the material's colour)" : " (facelight's default: the file has no colour)");
    out.notes.emplace_back(b);
  }
  if (textured != nullptr && out.colour == ColourSource::Texture && coloured != nullptr)
    out.notes.emplace_back("the file has a texture and vertex colours: the texture is used");

  // ---- up axis and unit ------------------------------------------------------------------------------------------
  out.upUsed = o.up == UpAxis::Z ? 'z' : 'y';
  if (o.up == UpAxis::Auto && !gltf)
    out.notes.emplace_back(
        "the file does not say its up axis (OBJ and PLY have none): y up assumed (Blender's and MeshLab's "
        "export default); if the find lies on its side, re-bake with --up z");
  if (gltf && o.up == UpAxis::Z) out.notes.emplace_back("glTF is y up by its specification; --up z overrides it");
  if (gltf && o.unitGiven && o.unit != Unit::Metre)
    out.notes.emplace_back("glTF is in metres by its specification; --unit " + std::string(toString(o.unit)) +
                           " scales it anyway");
  const auto scale = static_cast<float>(metresPer(o.unit));

  // ---- merge -------------------------------------------------------------------------------------------------
  Mesh& m = out.mesh;
  m.name = path.stem().string();
  m.albedo = uniform;
  bool normalsMissing = false;
  std::size_t otherTexture = 0, nonFinite = 0, total = 0;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* am = scene->mMeshes[mi];
    if ((am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) continue;
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    if (out.colour == ColourSource::Texture && am != textured) {
      aiString ref;
      const aiMaterial* mat =
          am->mMaterialIndex < scene->mNumMaterials ? scene->mMaterials[am->mMaterialIndex] : nullptr;
      const bool same = mat != nullptr && am->mTextureCoords[0] != nullptr &&
                        (mat->GetTexture(aiTextureType_BASE_COLOR, 0, &ref) == aiReturn_SUCCESS ||
                         mat->GetTexture(aiTextureType_DIFFUSE, 0, &ref) == aiReturn_SUCCESS) &&
                        ref == texRef;
      if (!same) ++otherTexture;
    }
    if (am->mNormals == nullptr) normalsMissing = true;
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      ++total;
      Vec3f p(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
      if (!p.allFinite()) ++nonFinite;
      Vec3f n =
          am->mNormals != nullptr ? Vec3f(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z) : Vec3f(0, 0, 0);
      if (out.upUsed == 'y') {
        p = Vec3f(p.x(), -p.z(), p.y());
        n = Vec3f(n.x(), -n.z(), n.y());
      }
      const float len = n.norm();
      m.positions.push_back(scale * p);
      m.normals.push_back(len > 1e-20f && std::isfinite(len) ? Vec3f(n / len) : Vec3f(0, 0, 0));
      if (out.colour == ColourSource::Texture) {
        const aiVector3D* uv = am->mTextureCoords[0];
        m.uvs.emplace_back(uv != nullptr ? Vec2f(uv[v].x, uv[v].y) : Vec2f(0, 0));
      }
      if (out.colour == ColourSource::VertexColours) {
        const aiColor4D* c = am->mColors[0];
        Vec3f lin = uniform;
        if (c != nullptr) {
          lin = clamp01(Vec3f(c[v].r, c[v].g, c[v].b));
          // glTF's COLOR_0 is linear by its specification; PLY and OBJ colours are 8-bit sRGB by custom.
          if (!gltf) lin = Vec3f(srgbToLinear(lin.x()), srgbToLinear(lin.y()), srgbToLinear(lin.z()));
        }
        m.colours.push_back(lin.allFinite() ? lin : uniform);
      }
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) m.indices.push_back(base + face.mIndices[k]);
    }
  }
  if (nonFinite > 0)  // joined vertices of finite ones stay finite: only a guard
    return makeError(who + std::to_string(nonFinite) + " of " + std::to_string(total) +
                     " vertices have non-finite positions: refused");
  if (otherTexture > 0)
    out.notes.push_back(std::to_string(otherTexture) +
                        " mesh(es) of the file use another texture or none: one texture per find is supported, "
                        "they are drawn with '" +
                        out.textureName + "' at their UVs (merge the atlases to fix)");
  if (textureFactor != Vec3f(1, 1, 1)) {
    for (std::size_t i = 0; i < out.texture.rgb.size(); ++i)
      out.texture.rgb[i] = static_cast<std::uint8_t>(std::lround(
          255.0f * linearToSrgb(srgb8ToLinear(out.texture.rgb[i]) * textureFactor[static_cast<int>(i % 3)])));
    out.notes.emplace_back("the glTF base-colour factor was multiplied into the texture");
  }

  // ---- degenerate triangles: a repeated corner (by position) or zero area ------------------------------------------
  const Bounds bb = bounds(m);
  const float diag2 = std::max((bb.max - bb.min).squaredNorm(), 1e-30f);
  std::vector<std::uint32_t> kept;
  kept.reserve(m.indices.size());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const Vec3f& a = m.positions[m.indices[t]];
    const Vec3f& b = m.positions[m.indices[t + 1]];
    const Vec3f& c = m.positions[m.indices[t + 2]];
    const float area2 = (b - a).cross(c - a).norm();
    if (a == b || b == c || a == c || !(area2 > 1e-12f * diag2)) {
      ++out.degenerateDropped;
      continue;
    }
    kept.insert(kept.end(), {m.indices[t], m.indices[t + 1], m.indices[t + 2]});
  }
  m.indices = std::move(kept);
  if (m.indices.empty()) return makeError(who + "every triangle is degenerate (zero area)");
  if (out.degenerateDropped > 0)
    out.notes.push_back(std::to_string(out.degenerateDropped) +
                        " degenerate triangle(s) (zero area or a repeated "
                        "corner) dropped");
  // Unreferenced vertices (those of dropped triangles, loose points) out.
  {
    std::vector<std::uint32_t> remap(m.positions.size(), UINT32_MAX);
    std::uint32_t next = 0;
    for (auto& i : m.indices) {
      if (remap[i] == UINT32_MAX) remap[i] = next++;
      i = remap[i];
    }
    auto compact = [&](auto& v) {
      if (v.empty()) return;
      std::remove_reference_t<decltype(v)> c(next);
      for (std::size_t i = 0; i < remap.size(); ++i)
        if (remap[i] != UINT32_MAX) c[remap[i]] = v[i];
      v = std::move(c);
    };
    compact(m.positions);
    compact(m.normals);
    compact(m.uvs);
    compact(m.colours);
  }

  // ---- normals ------------------------------------------------------------------------------------------------
  std::size_t badNormals = 0;
  for (const auto& n : m.normals) badNormals += n == Vec3f(0, 0, 0) ? 1 : 0;
  if (normalsMissing || badNormals > 0) {
    Mesh copy = m;
    computeWeldedNormals(copy);
    if (normalsMissing) {
      m.normals = std::move(copy.normals);
      out.normalsComputed = true;
      out.notes.emplace_back("the file has no normals: computed (area-weighted, smoothed across UV seams)");
    } else {
      for (std::size_t i = 0; i < m.normals.size(); ++i)
        if (m.normals[i] == Vec3f(0, 0, 0)) m.normals[i] = copy.normals[i];
      out.notes.push_back(std::to_string(badNormals) + " zero or non-finite normal(s) replaced by computed ones");
    }
  }

  // ---- edges ----------------------------------------------------------------------------------------------------
  const EdgeCounts e = countEdges(m);
  out.nonManifoldEdges = e.nonManifold;
  out.borderEdges = e.border;
  if (e.nonManifold > 0)
    out.notes.push_back(std::to_string(e.nonManifold) +
                        " non-manifold edge(s) (shared by more than two triangles): kept; the simplifier leaves "
                        "them where they are and the shadows there may show the overlap");
  if (Status s = validate(m); !s) return makeError(who + s.error().message);
  return out;
}

}  // namespace facelight::mesh
