#pragma once
// The `facelight-bake report` subcommand (report.cpp).
#include <filesystem>
#include <string>

namespace facelight::bake {

struct ReportOptions {
  std::string model = "arch";
  int referenceSamples = 16384;
  int bakeSamples = 4096;
  int frames = 15;
  std::filesystem::path outDir = "docs/reports";
};

int runReport(const ReportOptions& o);

}  // namespace facelight::bake
