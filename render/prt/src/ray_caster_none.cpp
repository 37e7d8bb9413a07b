// The Embree backend as built without Embree (FACELIGHT_WITH_EMBREE=OFF or libembree-dev absent).
#include "facelight/render/ray_caster.hpp"

namespace facelight::prt {

bool embreeAvailable() { return false; }

namespace detail {
Result<std::unique_ptr<RayCaster>> makeEmbreeCaster(const mesh::Mesh& /*m*/) {
  return makeError(
      "ray caster: this build has no Embree backend (configure with -DFACELIGHT_WITH_EMBREE=ON and install "
      "libembree-dev); use the brute-force backend instead");
}
}  // namespace detail

}  // namespace facelight::prt
