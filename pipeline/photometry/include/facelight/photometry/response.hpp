#pragma once
// The camera's response: a pixel code (8-bit, 10-bit, … ) ↔ the encoded value e ∈ [0, 1] ↔ the relative linear
// signal s ∈ [0, 1] (1 = the sensor's full scale after gain). Four responses: sRGB (IEC 61966-2-1:1999 §5.2, the
// piecewise curve with the linear toe), a pure power law e = s^(1/γ), a linear sensor (e = s) and a tabulated curve
// (a board file's or a calibration's, e.g. recoverResponseDebevecMalik in response_recovery.hpp).
//
// A pixel at full scale only says the signal was at least where the top code starts, and a black pixel only that it
// was below where the first code ends: linearFromCode says which with a Bounded {value, bound}. docs/photometry.md.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/result.hpp"

namespace facelight::photometry {

/// What a value is: the value itself, or only a bound on it (a clipped pixel: Lower; a black pixel: Upper).
enum class Bound : std::uint8_t { Exact, Lower, Upper };
[[nodiscard]] std::string_view toString(Bound b);

struct Bounded {
  double value = 0;
  Bound bound = Bound::Exact;
  friend bool operator==(const Bounded&, const Bounded&) = default;
};

enum class ResponseKind : std::uint8_t { Srgb, Gamma, Linear, Table };

/// Encoded e ∈ [0, 1] ↔ linear s ∈ [0, 1], monotone increasing, 0 ↦ 0 and 1 ↦ 1. Immutable value type.
class CameraResponse {
 public:
  /// IEC 61966-2-1 sRGB: s = e/12.92 for e ≤ 0.04045, ((e + 0.055)/1.055)^2.4 above.
  [[nodiscard]] static CameraResponse srgb();
  /// A linear sensor (raw Bayer data, or an ISP with its gamma off).
  [[nodiscard]] static CameraResponse linear();
  /// s = e^γ (a "gamma 2.2" stream: γ = 2.2). γ must be finite and in [0.1, 10].
  [[nodiscard]] static Result<CameraResponse> gamma(double gamma);
  /// Tabulated: `linearOfCode[i]` is the linear signal of the encoded value i/(n−1), n ≥ 2 (one entry per code of a
  /// board's calibration, or fewer nodes), interpolated linearly between nodes. Must be finite, start at ≥ 0 and
  /// increase strictly; it is normalised so that its last entry is 1 (the scale is the exposure's, not the curve's).
  [[nodiscard]] static Result<CameraResponse> table(std::vector<double> linearOfCode);

  [[nodiscard]] ResponseKind kind() const { return kind_; }
  [[nodiscard]] double gammaValue() const { return gamma_; }                 ///< γ of a Gamma response, else 0
  [[nodiscard]] const std::vector<double>& nodes() const { return table_; }  ///< a Table response's nodes
  /// Encoded → linear; e is clamped to [0, 1] (NaN gives NaN).
  [[nodiscard]] double toLinear(double encoded) const;
  /// Linear → encoded; s is clamped to [0, 1] (NaN gives NaN).
  [[nodiscard]] double toEncoded(double linear) const;
  [[nodiscard]] std::string describe() const;  ///< "sRGB (IEC 61966-2-1)", "gamma 2.2", "linear", "table (256 nodes)"

 private:
  ResponseKind kind_ = ResponseKind::Srgb;
  double gamma_ = 0;
  std::vector<double> table_;
};

/// How a pixel's code is made: its bit depth, its response and (raw sensors) a black level.
struct PixelEncoding {
  int bits = 8;  ///< 8 or 10 for our cameras; anything in [1, 16] is accepted
  CameraResponse response = CameraResponse::srgb();
  double blackLevel_codes = 0;  ///< subtracted before the response (IMX219 raw: 64 of 1023); 0 for ISP output
  [[nodiscard]] double fullScale_codes() const;  ///< 2^bits − 1
  /// Bits outside [1, 16], a black level that is negative, non-finite or ≥ full scale − 1.
  [[nodiscard]] Status validate() const;
};

/// Code (may be fractional: a mean over a patch) → relative linear signal. A code within ½ code of full scale is
/// clipped: the signal was at least toLinear(of the top code's lower edge), Bound::Lower. A code within ½ code of
/// the black level is black: the signal was below toLinear(of the first code's upper edge), Bound::Upper. Errors:
/// a non-finite code, a code outside [0, full scale], an invalid encoding.
[[nodiscard]] Result<Bounded> linearFromCode(double code, const PixelEncoding& enc);

/// The code a relative linear signal is encoded to (not rounded: the caller rounds or keeps the fraction), clamped to
/// [black level, full scale]; `clipped` when the signal reached full scale (s ≥ 1), `black` when it is ≤ 0.
struct EncodedPixel {
  double code = 0;
  bool clipped = false;
  bool black = false;
};
/// Errors: a non-finite or negative signal, an invalid encoding.
[[nodiscard]] Result<EncodedPixel> codeFromLinear(double signal, const PixelEncoding& enc);

}  // namespace facelight::photometry
