#include "facelight/photometry/response.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace facelight::photometry {

std::string_view toString(Bound b) {
  switch (b) {
    case Bound::Exact: return "exact";
    case Bound::Lower: return "lower bound";
    case Bound::Upper: return "upper bound";
  }
  return "?";
}

CameraResponse CameraResponse::srgb() { return CameraResponse{}; }

CameraResponse CameraResponse::linear() {
  CameraResponse r;
  r.kind_ = ResponseKind::Linear;
  return r;
}

Result<CameraResponse> CameraResponse::gamma(double gamma) {
  if (!std::isfinite(gamma) || gamma < 0.1 || gamma > 10)
    return makeError("camera response: gamma = " + std::to_string(gamma) + " is not in [0.1, 10]");
  CameraResponse r;
  r.kind_ = ResponseKind::Gamma;
  r.gamma_ = gamma;
  return r;
}

Result<CameraResponse> CameraResponse::table(std::vector<double> linearOfCode) {
  if (linearOfCode.size() < 2)
    return makeError("camera response table: " + std::to_string(linearOfCode.size()) + " nodes (at least 2)");
  for (std::size_t i = 0; i < linearOfCode.size(); ++i) {
    if (!std::isfinite(linearOfCode[i]))
      return makeError("camera response table: node " + std::to_string(i) + " is not finite");
    if (i == 0 && linearOfCode[0] < 0) return makeError("camera response table: node 0 is negative");
    if (i > 0 && !(linearOfCode[i] > linearOfCode[i - 1]))
      return makeError("camera response table: node " + std::to_string(i) + " does not increase (" +
                       std::to_string(linearOfCode[i - 1]) + " then " + std::to_string(linearOfCode[i]) + ")");
  }
  const double top = linearOfCode.back();
  for (double& v : linearOfCode) v /= top;
  CameraResponse r;
  r.kind_ = ResponseKind::Table;
  r.table_ = std::move(linearOfCode);
  return r;
}

double CameraResponse::toLinear(double e) const {
  if (std::isnan(e)) return e;
  e = std::clamp(e, 0.0, 1.0);
  switch (kind_) {
    case ResponseKind::Srgb: return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
    case ResponseKind::Gamma: return std::pow(e, gamma_);
    case ResponseKind::Linear: return e;
    case ResponseKind::Table: {
      const double pos = e * static_cast<double>(table_.size() - 1);
      const auto i = std::min(static_cast<std::size_t>(pos), table_.size() - 2);
      const double f = pos - static_cast<double>(i);
      return table_[i] + f * (table_[i + 1] - table_[i]);
    }
  }
  return e;
}

double CameraResponse::toEncoded(double s) const {
  if (std::isnan(s)) return s;
  s = std::clamp(s, 0.0, 1.0);
  switch (kind_) {
    case ResponseKind::Srgb: return s <= 0.0031308 ? 12.92 * s : 1.055 * std::pow(s, 1 / 2.4) - 0.055;
    case ResponseKind::Gamma: return std::pow(s, 1 / gamma_);
    case ResponseKind::Linear: return s;
    case ResponseKind::Table: {
      if (s <= table_.front()) return 0;
      const auto it = std::upper_bound(table_.begin(), table_.end(), s);
      if (it == table_.end()) return 1;
      const auto i = static_cast<std::size_t>(it - table_.begin()) - 1;
      const double f = (s - table_[i]) / (table_[i + 1] - table_[i]);
      return (static_cast<double>(i) + f) / static_cast<double>(table_.size() - 1);
    }
  }
  return s;
}

std::string CameraResponse::describe() const {
  std::ostringstream o;
  switch (kind_) {
    case ResponseKind::Srgb: o << "sRGB (IEC 61966-2-1)"; break;
    case ResponseKind::Gamma: o << "gamma " << gamma_; break;
    case ResponseKind::Linear: o << "linear"; break;
    case ResponseKind::Table: o << "table (" << table_.size() << " nodes)"; break;
  }
  return o.str();
}

double PixelEncoding::fullScale_codes() const { return std::ldexp(1.0, bits) - 1; }

Status PixelEncoding::validate() const {
  if (bits < 1 || bits > 16) return makeError("pixel encoding: bits = " + std::to_string(bits) + " is not in [1, 16]");
  if (!std::isfinite(blackLevel_codes) || blackLevel_codes < 0 || blackLevel_codes >= fullScale_codes() - 1)
    return makeError("pixel encoding: black level " + std::to_string(blackLevel_codes) + " is not in [0, " +
                     std::to_string(fullScale_codes() - 1) + ")");
  return {};
}

Result<Bounded> linearFromCode(double code, const PixelEncoding& enc) {
  if (auto st = enc.validate(); !st) return st.error();
  const double full = enc.fullScale_codes(), black = enc.blackLevel_codes;
  if (!std::isfinite(code)) return makeError("pixel code is not finite");
  if (code < 0 || code > full)
    return makeError("pixel code " + std::to_string(code) + " is outside [0, " + std::to_string(full) + "]");
  const double span = full - black;
  if (code >= full - 0.5) return Bounded{enc.response.toLinear((span - 0.5) / span), Bound::Lower};
  if (code <= black + 0.5) return Bounded{enc.response.toLinear(0.5 / span), Bound::Upper};
  return Bounded{enc.response.toLinear((code - black) / span), Bound::Exact};
}

Result<EncodedPixel> codeFromLinear(double signal, const PixelEncoding& enc) {
  if (auto st = enc.validate(); !st) return st.error();
  if (!std::isfinite(signal)) return makeError("linear signal is not finite");
  if (signal < 0) return makeError("linear signal " + std::to_string(signal) + " is negative");
  const double full = enc.fullScale_codes(), black = enc.blackLevel_codes;
  EncodedPixel p;
  p.clipped = signal >= 1;
  p.black = signal <= 0;
  p.code = black + (full - black) * enc.response.toEncoded(std::min(signal, 1.0));
  return p;
}

}  // namespace facelight::photometry
