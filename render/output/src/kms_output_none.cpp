// The KMS output as built without libgbm/libdrm (FACELIGHT_WITH_KMS=OFF or the libraries absent).
#include "facelight/render/output.hpp"

namespace facelight::output {

Result<std::unique_ptr<Output>> KmsOutput::create(const KmsOptions& /*options*/) {
  return makeError(
      "KMS output: this build has no KMS support (configure with -DFACELIGHT_WITH_KMS=ON and install "
      "libgbm-dev and libdrm-dev)");
}

}  // namespace facelight::output
