// Embree 3 backend (Debian libembree-dev 3.13). Two-sided triangles, robust traversal, one device per caster.
#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <string>

#include "facelight/render/ray_caster.hpp"

namespace facelight::prt {

bool embreeAvailable() { return true; }

namespace detail {
namespace {

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
using DeviceHandle = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using SceneHandle = std::unique_ptr<RTCSceneTy, SceneDeleter>;

std::string deviceError(RTCDevice d, const char* what) {
  return std::string("embree: ") + what + " failed (error " + std::to_string(static_cast<int>(rtcGetDeviceError(d))) +
         ")";
}

class EmbreeCaster final : public RayCaster {
 public:
  EmbreeCaster(const mesh::Mesh& m, DeviceHandle device, SceneHandle scene)
      : mesh_(m), device_(std::move(device)), scene_(std::move(scene)) {}

  bool occluded(const Ray& ray) const override {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r = toRtc(ray);
    rtcOccluded1(scene_.get(), &ctx, &r);
    return r.tfar == -std::numeric_limits<float>::infinity();
  }

  std::optional<Hit> intersect(const Ray& ray) const override {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray = toRtc(ray);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_.get(), &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    return Hit{rh.hit.primID, rh.hit.u, rh.hit.v, rh.ray.tfar, frontFacing(mesh_, rh.hit.primID, ray.direction)};
  }

  std::string_view backend() const override { return "embree"; }

 private:
  static RTCRay toRtc(const Ray& ray) {
    RTCRay r;
    r.org_x = ray.origin.x();
    r.org_y = ray.origin.y();
    r.org_z = ray.origin.z();
    r.dir_x = ray.direction.x();
    r.dir_y = ray.direction.y();
    r.dir_z = ray.direction.z();
    r.tnear = ray.tNear;
    r.tfar = ray.tFar;
    r.time = 0;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
    return r;
  }

  mesh::Mesh mesh_;  // for the front-face test
  DeviceHandle device_;
  SceneHandle scene_;
};

}  // namespace

Result<std::unique_ptr<RayCaster>> makeEmbreeCaster(const mesh::Mesh& m) {
  DeviceHandle device(rtcNewDevice("verbose=0"));
  if (!device)
    return makeError("embree: rtcNewDevice failed (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  SceneHandle scene(rtcNewScene(device.get()));
  if (!scene) return makeError(deviceError(device.get(), "rtcNewScene"));
  rtcSetSceneFlags(scene.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene.get(), RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  if (geom == nullptr) return makeError(deviceError(device.get(), "rtcNewGeometry"));
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), m.positions.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), m.triangleCount()));
  if (vb == nullptr || ib == nullptr) {
    rtcReleaseGeometry(geom);
    return makeError(deviceError(device.get(), "rtcSetNewGeometryBuffer"));
  }
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) vb[3 * i + static_cast<std::size_t>(k)] = m.positions[i][k];
  }
  for (std::size_t i = 0; i < m.indices.size(); ++i) ib[i] = m.indices[i];
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene.get(), geom);
  rtcReleaseGeometry(geom);  // the scene holds its own reference
  rtcCommitScene(scene.get());
  if (rtcGetDeviceError(device.get()) != RTC_ERROR_NONE) return makeError(deviceError(device.get(), "rtcCommitScene"));
  return std::unique_ptr<RayCaster>(std::make_unique<EmbreeCaster>(m, std::move(device), std::move(scene)));
}

}  // namespace detail
}  // namespace facelight::prt
