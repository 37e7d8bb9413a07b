// The data folder's run-time choice (facelight/install_paths.hpp).
#include "facelight/install_paths.hpp"

#include <system_error>

namespace facelight_build_paths {

namespace {

std::filesystem::path canonicalOrSame(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::path c = std::filesystem::weakly_canonical(p, ec);
  return ec ? p.lexically_normal() : c;
}

/// Whether `inner` is `outer` or lies below it, comparing whole path components.
bool within(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator's empty last component
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

std::filesystem::path dataDir(const std::filesystem::path& program, const std::filesystem::path& buildTree,
                              const std::filesystem::path& sourceAssets, const std::filesystem::path& installed) {
  if (!buildTree.empty() && within(canonicalOrSame(program), canonicalOrSame(buildTree))) return sourceAssets;
  return installed;
}

std::filesystem::path dataDir() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return installDataDir();
  return dataDir(self, binaryDir(), std::filesystem::path(sourceDir()) / "assets", installDataDir());
}

}  // namespace facelight_build_paths
