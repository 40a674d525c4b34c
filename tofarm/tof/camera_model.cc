#include "tofarm/tof/camera_model.h"

#include <cmath>
#include <stdexcept>

#include "tofarm/common/units.h"

namespace tofarm::tof {

using common::Vector2;
using common::Vector3;

double CameraConfig::UnambiguousRange() const {
  return common::kSpeedOfLight / (2.0 * modulation_frequency_hz);
}

void CameraConfig::Validate() const {
  const auto& k = intrinsics;
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("camera '" + name + "': " + what);
  };
  if (k.width < 1 || k.width > 8192) fail("width_px must be in [1, 8192]");
  if (k.height < 1 || k.height > 8192) fail("height_px must be in [1, 8192]");
  if (!(k.fx > 0) || !std::isfinite(k.fx)) fail("fx_px must be > 0");
  if (!(k.fy > 0) || !std::isfinite(k.fy)) fail("fy_px must be > 0");
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy)) fail("cx_px and cy_px must be finite");
  for (double d : {k.k1, k.k2, k.k3, k.p1, k.p2}) {
    if (!std::isfinite(d) || std::abs(d) > 10) fail("distortion coefficients must be in [-10, 10]");
  }
  if (!(modulation_frequency_hz >= 1e5 && modulation_frequency_hz <= 1e9)) {
    fail("modulation_frequency_hz must be in [1e5, 1e9]");
  }
  if (!(saturation_level_counts > 0)) fail("saturation_level_counts must be > 0");
  if (!(min_amplitude_counts >= 0)) fail("min_amplitude_counts must be >= 0");
}

CameraConfig Sr4000Config() {
  CameraConfig c;
  c.name = "sr4000";
  c.intrinsics.width = 176;
  c.intrinsics.height = 144;
  c.intrinsics.fx = 88.0 / std::tan(common::DegToRad(21.8));
  c.intrinsics.fy = 72.0 / std::tan(common::DegToRad(17.3));
  c.intrinsics.cx = 87.5;
  c.intrinsics.cy = 71.5;
  c.modulation_frequency_hz = 30e6;
  c.saturation_level_counts = 65535;
  c.min_amplitude_counts = 5.0;
  return c;
}

CameraConfig ReadCameraConfig(const common::YamlNode& node) {
  const std::string preset = node.String("preset", "sr4000", {"sr4000"});
  CameraConfig c = Sr4000Config();
  (void)preset;
  auto& k = c.intrinsics;
  k.width = node.Integer("width_px", k.width, {1, 8192});
  k.height = node.Integer("height_px", k.height, {1, 8192});
  // A field of view sets the focal length for the (possibly new) image size.
  if (node.Has("horizontal_fov_deg")) {
    if (node.Has("fx_px")) node.Fail("horizontal_fov_deg", "give either fx_px or horizontal_fov_deg");
    const double fov = node.Number("horizontal_fov_deg", 43.6, {1, 179});
    k.fx = 0.5 * k.width / std::tan(common::DegToRad(fov / 2));
  } else if (node.Has("width_px")) {
    k.fx = k.fx * k.width / 176.0;
  }
  if (node.Has("vertical_fov_deg")) {
    if (node.Has("fy_px")) node.Fail("vertical_fov_deg", "give either fy_px or vertical_fov_deg");
    const double fov = node.Number("vertical_fov_deg", 34.6, {1, 179});
    k.fy = 0.5 * k.height / std::tan(common::DegToRad(fov / 2));
  } else if (node.Has("height_px")) {
    k.fy = k.fy * k.height / 144.0;
  }
  k.fx = node.Number("fx_px", k.fx, common::kPositive);
  k.fy = node.Number("fy_px", k.fy, common::kPositive);
  k.cx = node.Number("cx_px", (k.width - 1) / 2.0, {-1e4, 1e4});
  k.cy = node.Number("cy_px", (k.height - 1) / 2.0, {-1e4, 1e4});
  k.k1 = node.Number("k1", 0, {-10, 10});
  k.k2 = node.Number("k2", 0, {-10, 10});
  k.k3 = node.Number("k3", 0, {-10, 10});
  k.p1 = node.Number("p1", 0, {-1, 1});
  k.p2 = node.Number("p2", 0, {-1, 1});
  c.modulation_frequency_hz = node.Number("modulation_frequency_hz", c.modulation_frequency_hz,
                                          {1e5, 1e9});
  c.saturation_level_counts =
      node.Number("saturation_level_counts", c.saturation_level_counts, {1, 1e9});
  c.min_amplitude_counts = node.Number("min_amplitude_counts", c.min_amplitude_counts, {0, 1e9});
  c.name = node.document();
  c.Validate();
  return c;
}

CameraConfig LoadCameraConfig(const std::filesystem::path& path) {
  const auto root = common::YamlNode::LoadFile(path);
  CameraConfig c = ReadCameraConfig(root);
  root.CheckAllKeysUsed();
  return c;
}

common::Json CameraConfigJson(const CameraConfig& c) {
  const CameraIntrinsics& k = c.intrinsics;
  return common::Json::MakeObject()
      .Set("width_px", k.width)
      .Set("height_px", k.height)
      .Set("fx_px", k.fx)
      .Set("fy_px", k.fy)
      .Set("cx_px", k.cx)
      .Set("cy_px", k.cy)
      .Set("k1", k.k1)
      .Set("k2", k.k2)
      .Set("k3", k.k3)
      .Set("p1", k.p1)
      .Set("p2", k.p2)
      .Set("modulation_frequency_hz", c.modulation_frequency_hz)
      .Set("saturation_level_counts", c.saturation_level_counts)
      .Set("min_amplitude_counts", c.min_amplitude_counts);
}

CameraConfig CameraConfigFromArgument(const std::string& preset_or_file) {
  if (preset_or_file == "sr4000") return Sr4000Config();
  return LoadCameraConfig(preset_or_file);
}

CameraModel::CameraModel(CameraConfig config) : config_(std::move(config)) {
  config_.Validate();
  const auto& k = config_.intrinsics;
  rays_.resize(static_cast<std::size_t>(k.width) * k.height);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      rays_[static_cast<std::size_t>(v) * k.width + u] = Unproject(Vector2(u, v));
    }
  }
  ray_x_.resize(rays_.size());
  ray_y_.resize(rays_.size());
  ray_z_.resize(rays_.size());
  for (std::size_t i = 0; i < rays_.size(); ++i) {
    ray_x_[i] = static_cast<float>(rays_[i].x());
    ray_y_[i] = static_cast<float>(rays_[i].y());
    ray_z_[i] = static_cast<float>(rays_[i].z());
  }
}

Vector2 CameraModel::Distort(const Vector2& xn) const {
  const auto& k = config_.intrinsics;
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  return {x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x),
          y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y};
}

Vector2 CameraModel::Undistort(const Vector2& xd) const {
  const auto& k = config_.intrinsics;
  if (!k.HasDistortion()) return xd;
  Vector2 x = xd;
  for (int it = 0; it < 20; ++it) {
    const Vector2 f = Distort(x) - xd;
    if (f.squaredNorm() < 1e-30) break;
    // Jacobian of Distort at x.
    const double px = x.x(), py = x.y();
    const double r2 = px * px + py * py;
    const double radial = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const double dradial_dr2 = k.k1 + r2 * (2 * k.k2 + 3 * r2 * k.k3);
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2 * px * px * dradial_dr2 + 2 * k.p1 * py + 6 * k.p2 * px;
    J(0, 1) = 2 * px * py * dradial_dr2 + 2 * k.p1 * px + 2 * k.p2 * py;
    J(1, 0) = 2 * px * py * dradial_dr2 + 2 * k.p1 * px + 2 * k.p2 * py;
    J(1, 1) = radial + 2 * py * py * dradial_dr2 + 6 * k.p1 * py + 2 * k.p2 * px;
    x -= J.partialPivLu().solve(f);
  }
  return x;
}

std::optional<Vector2> CameraModel::Project(const Vector3& p_C) const {
  if (!(p_C.z() > 0)) return std::nullopt;
  const auto& k = config_.intrinsics;
  const Vector2 xd = Distort(Vector2(p_C.x() / p_C.z(), p_C.y() / p_C.z()));
  return Vector2(k.fx * xd.x() + k.cx, k.fy * xd.y() + k.cy);
}

Vector3 CameraModel::Unproject(const Vector2& pixel) const {
  const auto& k = config_.intrinsics;
  const Vector2 xd((pixel.x() - k.cx) / k.fx, (pixel.y() - k.cy) / k.fy);
  const Vector2 xn = Undistort(xd);
  return Vector3(xn.x(), xn.y(), 1.0).normalized();
}

}  // namespace tofarm::tof
