#include "tofarm/objects/change_detection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace tofarm::objects {

void ChangeConfig::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("change detection: " + what); };
  if (!(k_sigma > 0)) fail("k_sigma must be > 0");
  if (!(grow_k_sigma > 0 && grow_k_sigma <= k_sigma)) fail("grow_k_sigma must be in (0, k_sigma]");
  if (!(floor > 0)) fail("floor must be > 0");
  if (!(flying_jump > 0)) fail("flying_jump must be > 0");
  if (min_pixels < 1) fail("min_pixels must be at least 1");
  if (!(max_changed_fraction > 0 && max_changed_fraction <= 1)) fail("max_changed_fraction must be in (0, 1]");
  if (!(min_amplitude_counts >= 0)) fail("min_amplitude_counts must be >= 0");
}

namespace {

// The 8-connected components of the non-zero pixels of `mask` (which is consumed), each with its
// pixels in scan order and its bounding box.
std::vector<ChangeSegment> Components(std::vector<std::uint8_t>& mask, int w, int h) {
  std::vector<ChangeSegment> out;
  std::vector<int> stack;
  for (int start = 0; start < w * h; ++start) {
    if (mask[static_cast<std::size_t>(start)] != 1) continue;
    ChangeSegment s;
    s.min_u = s.max_u = start % w;
    s.min_v = s.max_v = start / w;
    stack.assign(1, start);
    mask[static_cast<std::size_t>(start)] = 3;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      s.pixels.push_back(i);
      const int u = i % w, v = i / w;
      s.min_u = std::min(s.min_u, u);
      s.max_u = std::max(s.max_u, u);
      s.min_v = std::min(s.min_v, v);
      s.max_v = std::max(s.max_v, v);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int uu = u + dx, vv = v + dy;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const auto j = static_cast<std::size_t>(vv * w + uu);
          if (mask[j] == 1) {
            mask[j] = 3;
            stack.push_back(static_cast<int>(j));
          }
        }
      }
    }
    std::sort(s.pixels.begin(), s.pixels.end());
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

double DifferenceSigma(const BackgroundModel& bg, const tof::Frame& f, std::size_t k, double n) {
  const double s_bg = std::isfinite(bg.distance_std[k]) ? bg.distance_std[k] : 0.0;
  const double s_f = !f.distance_std.empty() && std::isfinite(f.distance_std[k]) ? f.distance_std[k] : s_bg;
  return std::sqrt(s_bg * s_bg / std::max(bg.frames, 1) + s_f * s_f / n);
}

ChangeResult DetectChanges(const BackgroundModel& bg, const tof::Frame& f, int frames, const ChangeConfig& config,
                           const std::vector<std::uint8_t>& exclude) {
  config.Validate();
  if (bg.width != f.width || bg.height != f.height) {
    throw std::invalid_argument("change detection: the background is " + std::to_string(bg.width) + "×" +
                                std::to_string(bg.height) + " pixels, the scene " + std::to_string(f.width) + "×" +
                                std::to_string(f.height));
  }
  if (!exclude.empty() && static_cast<int>(exclude.size()) != f.pixel_count()) {
    throw std::invalid_argument("change detection: the exclusion mask has the wrong size");
  }
  const int w = f.width, h = f.height, n = f.pixel_count();
  const double scene_frames = std::max(frames, 1);
  ChangeResult result;
  std::vector<std::uint8_t> fg(static_cast<std::size_t>(n), 0);
  std::vector<std::uint8_t> strong(static_cast<std::size_t>(n), 0);
  // The scene average's σ per pixel: a mixed pixel's jumps must stand out of it.
  std::vector<float> mean_sigma(static_cast<std::size_t>(n), 0.0f);
  int both_valid = 0, changed = 0;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!bg.valid(i) || !f.valid(i)) continue;
    ++both_valid;
    const double s_bg = std::isfinite(bg.distance_std[k]) ? bg.distance_std[k] : 0.0;
    const double s_f = !f.distance_std.empty() && std::isfinite(f.distance_std[k]) ? f.distance_std[k] : s_bg;
    const double sigma = DifferenceSigma(bg, f, k, scene_frames);
    mean_sigma[k] = static_cast<float>(s_f / std::sqrt(scene_frames));
    const double threshold = std::max(config.k_sigma * sigma, config.floor);
    const double grow_threshold = std::max(config.grow_k_sigma * sigma, config.floor);
    const double nearer = bg.distance[k] - f.distance[k];
    if (std::abs(nearer) > threshold) ++changed;
    if (nearer > grow_threshold && (exclude.empty() || exclude[k] == 0)) {
      fg[k] = 1;
      strong[k] = nearer > threshold ? 1 : 0;
    }
  }
  result.changed_fraction = both_valid > 0 ? static_cast<double>(changed) / both_valid : 0.0;
  if (both_valid == 0 || result.changed_fraction > config.max_changed_fraction) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "%.0f %% of the pixels differ from the background: it was taken from another camera pose "
                  "(or of another scene); take it again",
                  100 * result.changed_fraction);
    result.reason = both_valid == 0 ? "no pixel is valid in both the background and the scene" : text;
    return result;
  }

  // Mixed pixels: between a nearer and a farther neighbour across a depth edge.
  auto d = [&](int u, int v) { return static_cast<double>(f.distance[static_cast<std::size_t>(v * w + u)]); };
  const int du[4] = {1, 0, 1, 1}, dv[4] = {0, 1, 1, -1};
  for (int v = 1; v + 1 < h; ++v) {
    for (int u = 1; u + 1 < w; ++u) {
      const auto k = static_cast<std::size_t>(v * w + u);
      if (!fg[k]) continue;
      const double c = d(u, v);
      // Noise alone must not make a pixel look mixed: the jumps stand out of the differences' σ.
      const double jump = std::max(config.flying_jump, config.grow_k_sigma * std::sqrt(2.0) * mean_sigma[k]);
      for (int a = 0; a < 4; ++a) {
        const double p = d(u - du[a], v - dv[a]), q = d(u + du[a], v + dv[a]);
        if (!std::isfinite(p) || !std::isfinite(q)) continue;
        const double lo = std::min(p, q), hi = std::max(p, q);
        if (lo < c - jump && hi > c + jump) {
          fg[k] = 2;  // marked; cleared below so that the test above sees the original mask
          break;
        }
      }
    }
  }
  for (auto& m : fg) {
    if (m == 2) {
      m = 0;
      ++result.flying_pixels;
    }
  }

  // Erosion (erode = true) or dilation by a 3×3 square.
  auto morph = [&](const std::vector<std::uint8_t>& in, bool erode) {
    std::vector<std::uint8_t> out(in.size(), 0);
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        bool all = true, any = false;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int uu = u + dx, vv = v + dy;
            const bool on = uu >= 0 && vv >= 0 && uu < w && vv < h && in[static_cast<std::size_t>(vv * w + uu)];
            all = all && on;
            any = any || on;
          }
        }
        out[static_cast<std::size_t>(v * w + u)] = erode ? all : any;
      }
    }
    return out;
  };
  // Then one 3×3 dilation kept within the candidates gives back the outline.
  // Opening by a 2×2 square: the union of the 2×2 blocks wholly foreground (removes single
  // pixels and one-pixel lines; a 3×3 square removed the paper's cylinder at 1.3 m, 2–3
  // pixels across once its mixed edge pixels are gone).
  std::vector<std::uint8_t> opened2(fg.size(), 0);
  for (int v = 0; v + 1 < h; ++v) {
    for (int u = 0; u + 1 < w; ++u) {
      const std::size_t k = static_cast<std::size_t>(v * w + u);
      if (fg[k] && fg[k + 1] && fg[k + static_cast<std::size_t>(w)] && fg[k + static_cast<std::size_t>(w) + 1]) {
        opened2[k] = opened2[k + 1] = opened2[k + static_cast<std::size_t>(w)] =
            opened2[k + static_cast<std::size_t>(w) + 1] = 1;
      }
    }
  }
  const std::vector<std::uint8_t> opened = morph(opened2, false);
  for (int i = 0; i < n; ++i) fg[static_cast<std::size_t>(i)] &= opened[static_cast<std::size_t>(i)];

  for (ChangeSegment& c : Components(fg, w, h)) {
    const bool has_strong = std::any_of(c.pixels.begin(), c.pixels.end(),
                                        [&](int i) { return strong[static_cast<std::size_t>(i)] != 0; });
    if (has_strong && static_cast<int>(c.pixels.size()) >= config.min_pixels) result.segments.push_back(std::move(c));
  }
  // Pixels the background saw that are now below the camera's minimum amplitude: a dark object.
  std::vector<std::uint8_t> dark(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool was_seen = bg.valid(i) && bg.amplitude[k] >= config.min_amplitude_counts;
    const bool is_seen = f.valid(i) && f.amplitude[k] >= config.min_amplitude_counts;
    dark[k] = was_seen && !is_seen && (exclude.empty() || exclude[k] == 0) ? 1 : 0;
  }
  for (const ChangeSegment& c : Components(dark, w, h)) {
    if (static_cast<int>(c.pixels.size()) >= config.min_pixels) {
      result.dark_pixels = std::max(result.dark_pixels, static_cast<int>(c.pixels.size()));
    }
  }
  std::stable_sort(result.segments.begin(), result.segments.end(),
                   [](const ChangeSegment& a, const ChangeSegment& b) { return a.pixels.size() > b.pixels.size(); });
  return result;
}

}  // namespace tofarm::objects
