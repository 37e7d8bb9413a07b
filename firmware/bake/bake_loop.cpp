#include "bake_loop.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace facelight::bake {
namespace {

void drawBar(std::size_t done, std::size_t total, double seconds, std::uint64_t rays, bool tty) {
  const int width = 40;
  const double f = total == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total);
  const int fill = static_cast<int>(f * width);
  std::string bar(static_cast<std::size_t>(fill), '#');
  bar.resize(width, ' ');
  std::fprintf(stderr, "%s[%s] %5.1f%%  %zu/%zu vertex passes  %.2f Mrays/s%s", tty ? "\r" : "", bar.c_str(), 100.0 * f,
               done, total, seconds > 0 ? static_cast<double>(rays) / seconds / 1e6 : 0.0, tty ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace

BakeRun runBake(prt::TransferBaker& b, unsigned threads) {
  const std::size_t n = b.vertexCount();
  const bool tty = ::isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::uint64_t> rays{0};
  std::atomic<std::size_t> done{0};
  const std::size_t total = n * static_cast<std::size_t>(b.passes());
  const std::size_t chunk = 64;
  for (int pass = 0; pass < b.passes(); ++pass) {
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (;;) {
        const std::size_t first = next.fetch_add(chunk);
        if (first >= n) return;
        rays += b.run(pass, first, first + chunk);
        done += std::min(chunk, n - first);
      }
    };
    std::vector<std::thread> pool;
    for (unsigned i = 1; i < threads; ++i) pool.emplace_back(work);
    // The main thread works too, and redraws the bar between its chunks.
    auto lastDraw = std::chrono::steady_clock::now();
    for (;;) {
      const std::size_t first = next.fetch_add(chunk);
      if (first >= n) break;
      rays += b.run(pass, first, first + chunk);
      done += std::min(chunk, n - first);
      const auto now = std::chrono::steady_clock::now();
      if (now - lastDraw > std::chrono::milliseconds(tty ? 100 : 2000)) {
        drawBar(done, total, std::chrono::duration<double>(now - t0).count(), rays, tty);
        lastDraw = now;
      }
    }
    for (auto& t : pool) t.join();
    b.endPass(pass);
  }
  BakeRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.rays = rays.load();
  drawBar(total, total, r.seconds, r.rays, tty);
  if (tty) std::fprintf(stderr, "\n");
  return r;
}

}  // namespace facelight::bake
