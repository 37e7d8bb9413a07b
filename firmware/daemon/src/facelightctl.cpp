// facelightctl: asks the running facelightd over its diagnostics socket (field staff, over SSH).
//   facelightctl status        everything, as JSON (workers, cameras, IMU, the newest estimate)
//   facelightctl light         the newest estimate
//   facelightctl ping
//   facelightctl snapshot      the next front frame drawn with its face and light, and the next back frame as
//                              shown, written to front.png / back.png beside the socket
//   facelightctl record start [NAME] | record stop | record
//                              the session (frames, IMU, buttons) into facelightd's --record-dir, for --replay
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "facelight/daemon/diagnostics.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> words{"status"};
  std::string socket = "/run/facelight/diag.sock";
  if (const char* env = std::getenv("FACELIGHT_SOCKET"); env && *env) socket = env;
  double timeout_s = 5;
  CLI::App app{"facelightctl: ask the running facelightd"};
  app.add_option("request", words, "status | light | ping | snapshot | record [start [NAME] | stop]");
  app.add_option("--socket", socket, "diagnostics socket ($FACELIGHT_SOCKET)")->capture_default_str();
  app.add_option("--timeout", timeout_s, "seconds")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!(timeout_s > 0)) {
    std::fprintf(stderr, "facelightctl: --timeout must be > 0\n");
    return 2;
  }
  std::string request;
  for (const std::string& w : words) request += (request.empty() ? "" : " ") + w;
  auto reply = facelight::daemon::diagnosticsRequest(
      socket, request, std::chrono::duration_cast<facelight::Duration>(std::chrono::duration<double>(timeout_s)));
  if (!reply) {
    std::fprintf(stderr, "facelightctl: %s\n", reply.error().message.c_str());
    return 1;
  }
  std::printf("%s\n", reply->c_str());
  return reply->rfind("{\"error\"", 0) == 0 ? 1 : 0;
}
