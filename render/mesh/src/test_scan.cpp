#include "facelight/render/test_scan.hpp"

#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Exporter.hpp>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "facelight/render/scan_import.hpp"

namespace facelight::mesh {
namespace {

constexpr float kPiF = static_cast<float>(kPi);

float smoothstep(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

/// Radius of the profile at height fraction t ∈ [0, 1].
float profile(float t) {
  return 0.075f + 0.125f * std::pow(std::max(0.0f, std::sin(kPiF * std::clamp(t / 0.82f, 0.0f, 1.0f))), 1.2f) +
         0.02f * smoothstep(0.9f, 1.0f, t);
}

std::uint32_t hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

TextureImage paint(int px, std::uint64_t seed) {
  TextureImage t;
  t.width = t.height = std::max(8, px);
  t.rgb.resize(static_cast<std::size_t>(t.width) * static_cast<std::size_t>(t.height) * 3);
  for (int y = 0; y < t.height; ++y) {
    const float v = (static_cast<float>(y) + 0.5f) / static_cast<float>(t.height);
    for (int x = 0; x < t.width; ++x) {
      const float u = (static_cast<float>(x) + 0.5f) / static_cast<float>(t.width);
      float c[3] = {184, 107, 64};  // terracotta
      if (v < 0.2f) {
        const float du = u - 0.1f, dv = v - 0.1f;
        if (du * du + dv * dv < 0.095f * 0.095f) {
          c[0] = 150, c[1] = 92, c[2] = 60;  // the base, darker clay
        } else {
          c[0] = c[1] = c[2] = 128;  // unused
        }
      } else {
        const float s = (v - 0.2f) / 0.8f;
        const bool band = (s > 0.30f && s < 0.34f) || (s > 0.62f && s < 0.66f) || s > 0.95f;
        // A key pattern between the bands: 24 repeats around, black on clay.
        bool key = false;
        if (s > 0.44f && s < 0.56f) {
          const float a = std::fmod(u * 24.0f, 1.0f), b = (s - 0.44f) / 0.12f;
          key = b < 0.2f || (a < 0.2f && b < 0.8f) || (b > 0.6f && b < 0.8f && a < 0.6f) ||
                (a > 0.4f && a < 0.6f && b > 0.4f && b < 0.8f);
        }
        if (band || key) c[0] = 34, c[1] = 26, c[2] = 22;
      }
      const std::uint32_t h = hash32(static_cast<std::uint32_t>(x) * 73856093U ^
                                     static_cast<std::uint32_t>(y) * 19349663U ^ static_cast<std::uint32_t>(seed));
      const float noise = static_cast<float>(h % 13) - 6.0f;
      for (int k = 0; k < 3; ++k)
        t.rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(t.width) + static_cast<std::size_t>(x)) * 3 +
              static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::clamp(c[k] + noise, 0.0f, 255.0f));
    }
  }
  return t;
}

aiMesh* toAiMesh(const Mesh& m, bool yUp, bool uvs, bool colours) {
  auto* am = new aiMesh();
  am->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  am->mNumVertices = static_cast<unsigned>(m.vertexCount());
  am->mVertices = new aiVector3D[am->mNumVertices];
  am->mNormals = new aiVector3D[am->mNumVertices];
  auto conv = [yUp](const Vec3f& p) {
    return yUp ? aiVector3D(p.x(), p.z(), -p.y()) : aiVector3D(p.x(), p.y(), p.z());
  };
  for (unsigned i = 0; i < am->mNumVertices; ++i) {
    am->mVertices[i] = conv(m.positions[i]);
    am->mNormals[i] = conv(m.normals[i]);
  }
  if (uvs) {
    am->mNumUVComponents[0] = 2;
    am->mTextureCoords[0] = new aiVector3D[am->mNumVertices];
    for (unsigned i = 0; i < am->mNumVertices; ++i)
      am->mTextureCoords[0][i] = aiVector3D(m.uvs[i].x(), m.uvs[i].y(), 0);
  }
  if (colours) {
    am->mColors[0] = new aiColor4D[am->mNumVertices];
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      const Vec3f& c = m.colours[i];  // linear; PLY's are sRGB by custom
      am->mColors[0][i] = aiColor4D(linearToSrgb(c.x()), linearToSrgb(c.y()), linearToSrgb(c.z()), 1.0f);
    }
  }
  am->mNumFaces = static_cast<unsigned>(m.triangleCount());
  am->mFaces = new aiFace[am->mNumFaces];
  for (unsigned f = 0; f < am->mNumFaces; ++f) {
    am->mFaces[f].mNumIndices = 3;
    am->mFaces[f].mIndices = new unsigned[3];
    for (unsigned k = 0; k < 3; ++k) am->mFaces[f].mIndices[k] = m.indices[3 * f + k];
  }
  am->mMaterialIndex = 0;
  am->mName = aiString(m.name);
  return am;
}

/// A one-mesh, one-material scene (aiScene's destructor frees what is allocated here).
aiScene* sceneOf(const Mesh& m, bool yUp, bool uvs, bool colours, const std::string& texturePath,
                 const std::vector<unsigned char>* embeddedPng) {
  auto* s = new aiScene();
  s->mRootNode = new aiNode("root");
  s->mRootNode->mNumMeshes = 1;
  s->mRootNode->mMeshes = new unsigned[1]{0};
  s->mNumMeshes = 1;
  s->mMeshes = new aiMesh* [1] { toAiMesh(m, yUp, uvs, colours) };
  auto* mat = new aiMaterial();
  const aiString name("clay");
  mat->AddProperty(&name, AI_MATKEY_NAME);
  const aiColor4D white(1, 1, 1, 1);
  mat->AddProperty(&white, 1, AI_MATKEY_COLOR_DIFFUSE);
  if (!texturePath.empty()) {
    const aiString tex(texturePath);
    mat->AddProperty(&tex, AI_MATKEY_TEXTURE_DIFFUSE(0));
  }
  s->mNumMaterials = 1;
  s->mMaterials = new aiMaterial* [1] { mat };
  if (embeddedPng != nullptr) {
    auto* t = new aiTexture();
    t->mWidth = static_cast<unsigned>(embeddedPng->size());
    t->mHeight = 0;
    std::strcpy(t->achFormatHint, "png");
    t->pcData = new aiTexel[(embeddedPng->size() + sizeof(aiTexel) - 1) / sizeof(aiTexel)];
    std::memcpy(t->pcData, embeddedPng->data(), embeddedPng->size());
    s->mNumTextures = 1;
    s->mTextures = new aiTexture* [1] { t };
  }
  return s;
}

}  // namespace

TestScanParams testScanParamsFor(std::size_t triangles) {
  TestScanParams p;
  // 2·s·r + s with s = 2r: 4r² + 2r ≈ triangles.
  p.rings =
      std::max(3, static_cast<int>(std::lround((-2.0 + std::sqrt(4.0 + 16.0 * static_cast<double>(triangles))) / 8.0)));
  p.segments = 2 * p.rings;
  return p;
}

TestScan makeTestScan(const TestScanParams& p) {
  TestScan s;
  s.texture = paint(p.texturePx, p.seed);
  const int segs = std::max(p.segments, 3), rings = std::max(p.rings, 1);
  // Seeded smooth relief, periodic around (integer frequencies), so the seam's two columns are bit-identical.
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<float> ph(0.0f, 2.0f * kPiF);
  struct Wave {
    float kPhi, kT, a, b;
  };
  std::vector<Wave> waves;
  for (int k = 0; k < 6; ++k)
    waves.push_back({static_cast<float>(3 + 4 * k), static_cast<float>(2 + 3 * k), ph(rng), ph(rng)});
  auto position = [&](int i, int k) {
    const float t = static_cast<float>(k) / static_cast<float>(rings);
    const float phi = 2.0f * kPiF * static_cast<float>(i % segs) / static_cast<float>(segs);
    float r = profile(t);
    if (k > 0 && k < rings) {
      for (const Wave& w : waves)
        r += p.relief / 6.0f * 2.0f * std::sin(w.kPhi * phi + w.a) * std::sin(w.kT * kPiF * t + w.b);
    }
    return Vec3f(r * std::cos(phi), r * std::sin(phi), p.height * t);
  };
  Mesh side;
  for (int k = 0; k <= rings; ++k) {
    for (int i = 0; i <= segs; ++i) {
      side.positions.push_back(position(i, k));
      side.uvs.emplace_back(static_cast<float>(i) / static_cast<float>(segs),
                            0.2f + 0.8f * static_cast<float>(k) / static_cast<float>(rings));
    }
  }
  const auto row = static_cast<std::uint32_t>(segs + 1);
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(rings); ++k) {
    for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(segs); ++i) {
      const std::uint32_t a = k * row + i;
      for (std::uint32_t v : {a, a + 1, a + row + 1, a, a + row + 1, a + row}) side.indices.push_back(v);
    }
  }
  computeWeldedNormals(side);
  Mesh& m = s.mesh;
  m.name = "vessel";
  append(m, side);
  // The base: a fan with its own vertices (a hard edge at the rim, a UV island of its own).
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  m.positions.emplace_back(0, 0, 0);
  m.uvs.emplace_back(0.1f, 0.1f);
  for (int i = 0; i < segs; ++i) {
    m.positions.push_back(position(i, 0));
    const float phi = 2.0f * kPiF * static_cast<float>(i) / static_cast<float>(segs);
    m.uvs.emplace_back(0.1f + 0.09f * std::cos(phi), 0.1f + 0.09f * std::sin(phi));
  }
  m.normals.resize(m.positions.size(), Vec3f(0, 0, -1));
  for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(segs); ++i) {
    const std::uint32_t a = base + 1 + i, b = base + 1 + (i + 1) % static_cast<std::uint32_t>(segs);
    for (std::uint32_t v : {base, b, a}) m.indices.push_back(v);
  }
  m.colours.resize(m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) m.colours[i] = sampleLinear(s.texture, m.uvs[i]);
  return s;
}

Status exportTestScan(const TestScan& s, const std::filesystem::path& dir, const std::string& stem) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return makeError("'" + dir.string() + "': cannot create: " + ec.message());
  // The picture as a file stores its top row first: v = 1.
  cv::Mat img(s.texture.height, s.texture.width, CV_8UC3);
  for (int y = 0; y < s.texture.height; ++y) {
    const std::uint8_t* src = s.texture.rgb.data() + static_cast<std::size_t>(s.texture.height - 1 - y) *
                                                         static_cast<std::size_t>(s.texture.width) * 3;
    auto* dst = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < s.texture.width; ++x) {
      dst[3 * x] = src[3 * x + 2];
      dst[3 * x + 1] = src[3 * x + 1];
      dst[3 * x + 2] = src[3 * x];
    }
  }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) return makeError("test scan: PNG encoding failed");
  const auto pngPath = dir / (stem + ".png");
  if (!cv::imwrite(pngPath.string(), img)) return makeError("'" + pngPath.string() + "': write failed");
  Assimp::Exporter ex;
  struct Job {
    const char* format;
    std::string file;
    aiScene* scene;
  };
  const Job jobs[] = {
      {"glb2", stem + ".glb", sceneOf(s.mesh, true, true, false, "*0", &png)},
      {"obj", stem + ".obj", sceneOf(s.mesh, true, true, false, stem + ".png", nullptr)},
      {"ply", stem + ".ply", sceneOf(s.mesh, false, false, true, "", nullptr)},
  };
  Status st;
  for (const Job& j : jobs) {
    if (st && ex.Export(j.scene, j.format, (dir / j.file).string()) != aiReturn_SUCCESS)
      st = makeError("'" + (dir / j.file).string() + "': assimp export (" + j.format + "): " + ex.GetErrorString());
    delete j.scene;
  }
  return st;
}

}  // namespace facelight::mesh
