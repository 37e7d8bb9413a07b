#pragma once
// Outputs: where the renderer's frames go. Each output owns the EGL display and the GLES 3.0 context the renderer
// draws with, and a draw framebuffer of a fixed size.
//
// Threading: an output, and everything drawn into it, belongs to ONE thread (the render thread): EGL contexts are
// current per thread. Construct, beginFrame(), draw, present() all on that thread.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/result.hpp"

namespace facelight::output {

/// An RGBA8 frame read back from the GPU, top row first, tightly packed (stride = 4·width).
struct RgbaFrame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

class Output {
 public:
  virtual ~Output() = default;
  [[nodiscard]] virtual int width() const = 0;
  [[nodiscard]] virtual int height() const = 0;
  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Makes the context current on the calling thread and binds the draw framebuffer and viewport.
  [[nodiscard]] virtual Status beginFrame() = 0;
  /// The GL framebuffer object to draw into (0 for a window surface). Valid after construction.
  [[nodiscard]] virtual unsigned drawFramebuffer() const = 0;
  /// Shows (KMS: queues a page flip and waits for the previous one) or stores (surfaceless) the frame.
  [[nodiscard]] virtual Status present() = 0;
  /// Frames presented so far.
  [[nodiscard]] virtual std::uint64_t framesPresented() const = 0;
  /// The frame drawn since beginFrame(), read back before present() (after a KMS flip the buffer is undefined):
  /// glReadPixels of drawFramebuffer() at the output's size, top row first. A GPU→CPU copy and a pipeline stall:
  /// for snapshots and tests, not for every frame. The context must be current (the render thread).
  [[nodiscard]] Result<RgbaFrame> readDrawn() const;
};

struct SurfacelessOptions {
  int width = 1280;
  int height = 720;
  /// When set, every present() writes <dir>/frame_NNNNNN.png (the directory must exist).
  std::optional<std::filesystem::path> recordDirectory;
  /// Read every presented frame back into lastFrame() (tests, golden images). Always on when recording.
  bool readBack = true;
};

/// EGL on EGL_PLATFORM_SURFACELESS_MESA with an FBO (RGBA8 colour + 24-bit depth, 8-bit stencil).
class SurfacelessOutput final : public Output {
 public:
  [[nodiscard]] static Result<std::unique_ptr<SurfacelessOutput>> create(const SurfacelessOptions& options);
  ~SurfacelessOutput() override;
  SurfacelessOutput(const SurfacelessOutput&) = delete;
  SurfacelessOutput& operator=(const SurfacelessOutput&) = delete;

  int width() const override { return options_.width; }
  int height() const override { return options_.height; }
  std::string_view name() const override { return "egl-surfaceless"; }
  Status beginFrame() override;
  unsigned drawFramebuffer() const override { return fbo_; }
  Status present() override;
  std::uint64_t framesPresented() const override { return frames_; }

  /// The last presented frame (empty before the first present() or with readBack off).
  [[nodiscard]] const RgbaFrame& lastFrame() const { return last_; }
  /// GL_RENDERER of the context (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
  [[nodiscard]] const std::string& renderer() const { return renderer_; }

 private:
  struct Egl;
  SurfacelessOutput(SurfacelessOptions options, std::unique_ptr<Egl> egl);
  SurfacelessOptions options_;
  std::unique_ptr<Egl> egl_;
  unsigned fbo_ = 0, colour_ = 0, depth_ = 0;
  std::uint64_t frames_ = 0;
  RgbaFrame last_;
  std::string renderer_;
};

struct KmsOptions {
  /// DRM card node; empty: the first /dev/dri/card* with a connected connector.
  std::filesystem::path device;
  /// Connector name (e.g. "HDMI-A-1", "DSI-1"); empty: the first connected one.
  std::string connector;
};

/// GBM + EGL window surface + atomic KMS with page flip (the kmscube loop: swap, lock the front buffer, commit it
/// with a page-flip event, wait for the flip, release the buffer scanned out before).
/// create() fails with a clear error where there is no DRM device (no /dev/dri, as on a headless build machine),
/// no connected display, or no atomic modesetting.
class KmsOutput : public Output {
 public:
  [[nodiscard]] static Result<std::unique_ptr<Output>> create(const KmsOptions& options);
};

/// Writes an RGBA frame as PNG (via OpenCV's imwrite).
[[nodiscard]] Status writePng(const RgbaFrame& f, const std::filesystem::path& path);
/// Reads a PNG into an RGBA frame.
[[nodiscard]] Result<RgbaFrame> readPng(const std::filesystem::path& path);

}  // namespace facelight::output
