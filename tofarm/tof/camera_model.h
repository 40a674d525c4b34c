#pragma once
/// The range camera's geometry and sensor settings: pinhole intrinsics with
/// Brown–Conrady distortion (k1, k2, k3, p1, p2, OpenCV's convention), a unit view
/// ray precomputed for every pixel, projection and unprojection, and the
/// conversion of radial distance into calibrated Cartesian x, y, z in the camera
/// frame C (x right, y down, z forward), which is what the SR4000 does inside.
///
/// Pixel coordinates (u, v): u is the column, v the row, and pixel centres lie at
/// integer coordinates, so the image spans [-0.5, width - 0.5] × [-0.5, height - 0.5].

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/common/json.h"
#include "tofarm/common/yaml.h"

namespace tofarm::tof {

/// Pinhole intrinsics and lens distortion, in pixels.
struct CameraIntrinsics {
  int width = 176;
  int height = 144;
  double fx = 0;  ///< focal length along u, px
  double fy = 0;  ///< focal length along v, px
  double cx = 0;  ///< principal point column, px
  double cy = 0;  ///< principal point row, px
  double k1 = 0, k2 = 0, k3 = 0;  ///< radial distortion
  double p1 = 0, p2 = 0;          ///< tangential distortion
  bool HasDistortion() const { return k1 != 0 || k2 != 0 || k3 != 0 || p1 != 0 || p2 != 0; }
};

/// Everything the processing needs to know about a camera.
struct CameraConfig {
  std::string name = "sr4000";
  CameraIntrinsics intrinsics;
  double modulation_frequency_hz = 30e6;
  /// A capture at or above this count is saturated.
  double saturation_level_counts = 65535;
  /// Pixels whose demodulated amplitude A is below this are flagged low-amplitude.
  double min_amplitude_counts = 5.0;

  /// Throws std::invalid_argument naming the offending field when a value is out of range.
  void Validate() const;
  /// c / (2 f_mod): the largest range measured without wrapping, m (5 m at 30 MHz).
  double UnambiguousRange() const;
};

/// The SR4000 preset: 176 × 144 px, 43.6° × 34.6° field of view, fx = 88 / tan(21.8°),
/// fy = 72 / tan(17.3°), cx = 87.5, cy = 71.5, no distortion, 30 MHz, 16-bit captures.
CameraConfig Sr4000Config();

/// Reads a camera map (keys in docs/formats.md: `preset`, `width_px`, `height_px`, `fx_px`,
/// `fy_px` or `horizontal_fov_deg`/`vertical_fov_deg`, `cx_px`, `cy_px`, `k1` … `p2`,
/// `modulation_frequency_hz`, `saturation_level_counts`, `min_amplitude_counts`). Absent
/// keys keep the preset's values. Throws std::invalid_argument naming the key.
CameraConfig ReadCameraConfig(const common::YamlNode& node);
/// The camera map ReadCameraConfig reads, as JSON (every key but `preset`; numbers that read
/// back to the same double), e.g. for a recorded session's manifest.
common::Json CameraConfigJson(const CameraConfig& config);
/// Loads a camera YAML file, rejecting unknown keys.
CameraConfig LoadCameraConfig(const std::filesystem::path& path);
/// "sr4000" gives the preset; anything else is read as a YAML file path.
CameraConfig CameraConfigFromArgument(const std::string& preset_or_file);

class CameraModel {
 public:
  /// Validates the configuration and precomputes every pixel's unit view ray.
  explicit CameraModel(CameraConfig config);

  const CameraConfig& config() const { return config_; }
  const CameraIntrinsics& intrinsics() const { return config_.intrinsics; }
  int width() const { return config_.intrinsics.width; }
  int height() const { return config_.intrinsics.height; }
  int pixel_count() const { return width() * height(); }

  /// Unit view ray (frame C) through the centre of pixel index `i` = v * width + u.
  const common::Vector3& ray(int i) const { return rays_[static_cast<std::size_t>(i)]; }
  const std::vector<common::Vector3>& rays() const { return rays_; }
  /// The same unit rays rounded to float and stored as three arrays (structure of arrays),
  /// for vectorised per-pixel loops such as Demodulate.
  const std::vector<float>& ray_x() const { return ray_x_; }
  const std::vector<float>& ray_y() const { return ray_y_; }
  const std::vector<float>& ray_z() const { return ray_z_; }

  /// Projects a point in C onto the image (with distortion). nullopt when the point is
  /// not in front of the camera (z <= 0). The result may lie outside the image.
  std::optional<common::Vector2> Project(const common::Vector3& p_C) const;
  /// The unit view ray in C through pixel coordinates (u, v), undoing the distortion.
  common::Vector3 Unproject(const common::Vector2& pixel) const;
  /// The point at radial distance `distance` (m) along pixel i's ray: the calibrated x, y, z.
  common::Vector3 PointFromRadial(int i, double distance) const { return ray(i) * distance; }

  /// Applies the distortion to normalised image coordinates (x/z, y/z).
  common::Vector2 Distort(const common::Vector2& xn) const;
  /// Inverts Distort by Gauss–Newton (converges to < 1e-12 for realistic lenses).
  common::Vector2 Undistort(const common::Vector2& xd) const;

 private:
  CameraConfig config_;
  std::vector<common::Vector3> rays_;
  std::vector<float> ray_x_, ray_y_, ray_z_;
};

}  // namespace tofarm::tof
