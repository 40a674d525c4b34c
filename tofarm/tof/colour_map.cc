#include "tofarm/tof/colour_map.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace tofarm::tof {
namespace {

constexpr int kEntries = 256;
constexpr double kPi = 3.14159265358979323846;

struct Lab {
  double L, a, b;
};

/// Oklab → linear sRGB (Ottosson's published matrices).
std::array<double, 3> OklabToLinearSrgb(const Lab& c) {
  const double l_ = c.L + 0.3963377774 * c.a + 0.2158037573 * c.b;
  const double m_ = c.L - 0.1055613458 * c.a - 0.0638541728 * c.b;
  const double s_ = c.L - 0.0894841775 * c.a - 1.2914855480 * c.b;
  const double l = l_ * l_ * l_, m = m_ * m_ * m_, s = s_ * s_ * s_;
  return {4.0767416621 * l - 3.3077115913 * m + 0.2309699292 * s,
          -1.2684380046 * l + 2.6097574011 * m - 0.3413193965 * s,
          -0.0041960863 * l - 0.7034186147 * m + 1.7076147010 * s};
}

bool InGamut(const Lab& c) {
  for (double v : OklabToLinearSrgb(c)) {
    if (v < 0.0 || v > 1.0) return false;
  }
  return true;
}

/// The design curve before re-parametrisation: lightness 0.30 → 0.93, hue 265° → 100°, chroma
/// 0.075 + 0.065·t³, which stays inside the sRGB gamut along the whole curve (the gamut is
/// narrowest, about 0.086, for the blue-cyan hues at L ≈ 0.45); a bisection towards grey
/// guards the gamut all the same.
Lab Design(double t) {
  const double L = 0.30 + 0.63 * t;
  const double h = (265.0 - 165.0 * t) * kPi / 180.0;
  const double chroma = 0.075 + 0.065 * t * t * t;
  Lab c{L, chroma * std::cos(h), chroma * std::sin(h)};
  if (!InGamut(c)) {
    double lo = 0, hi = chroma;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      (InGamut({L, mid * std::cos(h), mid * std::sin(h)}) ? lo : hi) = mid;
    }
    c = {L, lo * std::cos(h), lo * std::sin(h)};
  }
  return c;
}

std::uint8_t ToSrgb8(double linear) {
  const double v = std::clamp(linear, 0.0, 1.0);
  const double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(255.0 * e));
}

struct Table {
  std::array<Lab, kEntries> lab;
  std::array<Rgb8, kEntries> rgb;
  Table() {
    // Sample the design curve finely, accumulate its Oklab arc length, and place the entries
    // at equal arc-length steps.
    const int n = 4096;
    std::vector<Lab> pts(n + 1);
    std::vector<double> len(n + 1, 0.0);
    for (int k = 0; k <= n; ++k) {
      pts[k] = Design(static_cast<double>(k) / n);
      if (k > 0) {
        len[k] = len[k - 1] + std::hypot(pts[k].L - pts[k - 1].L, pts[k].a - pts[k - 1].a,
                                         pts[k].b - pts[k - 1].b);
      }
    }
    int j = 0;
    for (int e = 0; e < kEntries; ++e) {
      const double target = len[n] * e / (kEntries - 1);
      while (j < n - 1 && len[j + 1] < target) ++j;
      const double span = len[j + 1] - len[j];
      const double f = span > 0 ? std::clamp((target - len[j]) / span, 0.0, 1.0) : 0.0;
      lab[e] = {pts[j].L + f * (pts[j + 1].L - pts[j].L), pts[j].a + f * (pts[j + 1].a - pts[j].a),
                pts[j].b + f * (pts[j + 1].b - pts[j].b)};
      const auto lin = OklabToLinearSrgb(lab[e]);
      rgb[e] = {ToSrgb8(lin[0]), ToSrgb8(lin[1]), ToSrgb8(lin[2])};
    }
  }
};

const Table& GetTable() {
  static const Table table;
  return table;
}

}  // namespace

Rgb8 RangeColour(double t) {
  if (std::isnan(t)) return kNanColour;
  const double c = std::clamp(t, 0.0, 1.0);
  return GetTable().rgb[static_cast<std::size_t>(std::lround(c * (kEntries - 1)))];
}

std::array<double, 3> RangeColourOklab(int k) {
  const Lab& c = GetTable().lab[static_cast<std::size_t>(std::clamp(k, 0, kEntries - 1))];
  return {c.L, c.a, c.b};
}

}  // namespace tofarm::tof
