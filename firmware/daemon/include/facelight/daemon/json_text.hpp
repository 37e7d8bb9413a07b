#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace facelight::daemon {

// JSON text of `j`, never throwing on what came in: nlohmann's plain dump() throws type_error 316 on a string that is
// not valid UTF-8, and strings here carry text from outside (a recording name in a request, a device's or a file's
// name, a recording's metadata). Invalid bytes become U+FFFD, so one bad string can no longer make every later answer
// an "internal error". Every dump of the daemon and facelightctl goes through here.
inline std::string dumpJson(const nlohmann::json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace facelight::daemon
