// facelightctl: asks the running facelightd over its diagnostics socket (field staff, over SSH).
//   facelightctl status        everything, as JSON (workers, cameras, IMU, the newest estimate)
//   facelightctl light         the newest estimate
//   facelightctl ping
//   facelightctl snapshot      the next front frame drawn with its face and light, and the next back frame as
//                              shown, written to front.png / back.png beside the socket
//   facelightctl record start [NAME] | record stop | record
//                              the session (frames, IMU, buttons) into facelightd's --record-dir, for --replay
//   --timeout SECONDS bounds the whole exchange, end to end: the connect (a daemon whose backlog is full is tried
//   again until then), writing the request and reading the answer each get what is left of it.
//   Exit status: 0 for an answer; 1 for an error answer ({"error": ...} at its top level), an answer that is not
//   JSON, or none (facelightd not running, the timeout passed, the connection closed mid-answer; said on stderr);
//   2 for a usage error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "facelight/core/checked.hpp"
#include "facelight/daemon/diagnostics.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> words{"status"};
  std::string socket = "/run/facelight/diag.sock";
  if (const char* env = std::getenv("FACELIGHT_SOCKET"); env && *env) socket = env;
  double timeout_s = 5;
  CLI::App app{"facelightctl: ask the running facelightd"};
  app.add_option("request", words, "status | light | ping | snapshot | record [start [NAME] | stop]");
  app.add_option("--socket", socket, "diagnostics socket ($FACELIGHT_SOCKET)")->capture_default_str();
  app.add_option("--timeout", timeout_s, "seconds for the whole exchange, the connect included")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!(timeout_s > 0)) {
    std::fprintf(stderr, "facelightctl: --timeout must be > 0\n");
    return 2;
  }
  std::string request;
  for (const std::string& w : words) request += (request.empty() ? "" : " ") + w;
  // Saturating: --timeout 1e300 is "as long as it takes", not a double that overflows the conversion.
  auto reply = facelight::daemon::diagnosticsRequest(socket, request, *facelight::checked::secondsSat(timeout_s));
  if (!reply) {
    std::fprintf(stderr, "facelightctl: %s\n", reply.error().message.c_str());
    return 1;
  }
  std::printf("%s\n", reply->c_str());
  // An "error" at the answer's top level is a refusal. Not a test of the text's first key: the daemon's JSON has its
  // keys in order, so snapshot's {"cameras": {...}, "error": "no snapshot written"} exited 0.
  const auto answer = nlohmann::json::parse(*reply, nullptr, false);
  if (answer.is_discarded()) {
    std::fprintf(stderr, "facelightctl: the answer is not JSON\n");
    return 1;
  }
  return answer.is_object() && answer.contains("error") ? 1 : 0;
}
