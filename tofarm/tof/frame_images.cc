#include "tofarm/tof/frame_images.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tofarm/tof/colour_map.h"
#include "tofarm/tof/png_image.h"

namespace tofarm::tof {
namespace {

void CheckFrame(const Frame& f) {
  const std::size_t n = static_cast<std::size_t>(f.width) * f.height;
  if (f.width < 1 || f.height < 1 || f.amplitude.size() != n || f.distance.size() != n ||
      f.flags.size() != n) {
    throw std::invalid_argument("frame of " + std::to_string(f.width) + "x" +
                                std::to_string(f.height) + " has images of the wrong size");
  }
}

std::string Format(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

std::string EncodeAmplitudePng(const Frame& frame) {
  CheckFrame(frame);
  double max = 0;
  for (float a : frame.amplitude) {
    if (std::isfinite(a) && a > max) max = a;
  }
  Gray16Image img;
  img.width = frame.width;
  img.height = frame.height;
  img.pixels.resize(frame.amplitude.size());
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    const float a = frame.amplitude[i];
    const bool ok = max > 0 && std::isfinite(a) && a > 0;
    img.pixels[i] = ok ? static_cast<std::uint16_t>(std::lround(65535.0 * (a / max))) : 0;
  }
  return EncodeGray16Png(img, {{"tofarm:amplitude_max", Format(max)}});
}

std::optional<RangeScale> AutoRangeScale(const Frame& frame) {
  CheckFrame(frame);
  bool any = false;
  RangeScale s{0, 0};
  for (int i = 0; i < frame.pixel_count(); ++i) {
    const float d = frame.distance[i];
    if (!frame.valid(i) || !std::isfinite(d)) continue;
    if (!any) s = {d, d};
    any = true;
    s.min_m = std::min<double>(s.min_m, d);
    s.max_m = std::max<double>(s.max_m, d);
  }
  if (!any) return std::nullopt;
  return s;
}

std::string EncodeRangePng(const Frame& frame, std::optional<RangeScale> scale) {
  CheckFrame(frame);
  if (!scale) scale = AutoRangeScale(frame);
  Rgb8Image img;
  img.width = frame.width;
  img.height = frame.height;
  img.pixels.resize(static_cast<std::size_t>(frame.pixel_count()) * 3);
  const double lo = scale ? scale->min_m : 0.0;
  const double span = scale ? scale->max_m - scale->min_m : 0.0;
  for (int i = 0; i < frame.pixel_count(); ++i) {
    const float d = frame.distance[i];
    Rgb8 c = kNanColour;
    if (frame.valid(i) && std::isfinite(d)) c = RangeColour(span > 0 ? (d - lo) / span : 0.0);
    for (int k = 0; k < 3; ++k) img.pixels[static_cast<std::size_t>(3 * i + k)] = c[k];
  }
  PngText text;
  if (scale) {
    text = {{"tofarm:range_min_m", Format(scale->min_m)},
            {"tofarm:range_max_m", Format(scale->max_m)}};
  }
  return EncodeRgb8Png(img, text);
}

}  // namespace tofarm::tof
