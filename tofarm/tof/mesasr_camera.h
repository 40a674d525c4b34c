#pragma once
/// A live SwissRanger SR4000 through Mesa Imaging's driver library, libmesasr (proprietary,
/// installed by the user from Mesa's package). The library is loaded at run time with
/// dlopen/dlsym, never linked, so tofarm builds and tests without it; the tests load a fake
/// libmesasr built in the test tree through the same path.
///
/// Frames follow the SR4000's conventions converted once here (facts and their sources in
/// ../shared/research/mesasr_api.md):
/// - x, y, z from SR_CoordTrfFlt (m, the library's calibrated lens model), whose axes are x
///   left, y up, z forward, into frame C (x right, y down, z forward): x_C = −x, y_C = −y,
///   z_C = z;
/// - distance: the radial distance from the distance image's encoding, (raw with its two
///   reserved low bits cleared) / 0xFFFF × c / (2 f_mod) (0xFFFF is the unambiguous range);
///   a raw 0 is a pixel under the amplitude threshold: invalid, flagged kPixelLowAmplitude;
/// - amplitude: the amplitude image's counts as sent (16-bit container);
/// - confidence: the confidence map (AM_CONF_MAP), 0–65535, higher is better; a pixel below
///   `min_confidence` is invalid.

#include <cstdint>
#include <memory>
#include <string>

#include "tofarm/tof/camera.h"

namespace tofarm::tof {

struct MesaSrOptions {
  enum class Link { kEthernet, kUsb };
  Link link = Link::kUsb;
  /// kEthernet: the camera's dotted IPv4 address.
  std::string address;
  /// kUsb: the serial number (the hex number on the camera's back); 0 opens the first camera.
  std::uint32_t usb_serial = 0;
  /// The library to load: a path, or empty for "libmesasr.so" then "libmesasr.so.1.0.14"
  /// through the dynamic loader's search (LD_LIBRARY_PATH, the ld.so cache, /usr/lib).
  std::string library;
  /// Integration time, ms: 0.3 + 0.1 n for the SR4000's byte n = 0…255 (0.3–25.8 ms);
  /// rounded to the nearest 0.1 ms step.
  double integration_time_ms = 3.3;
  /// 29, 30, 31, 14.5, 15 or 15.5 MHz (the SR4000's calibrated frequencies); Hz.
  double modulation_frequency_hz = 30e6;
  /// Pixels with a lower amplitude read distance 0 (invalid); counts, 0–65535.
  int amplitude_threshold_counts = 0;
  /// AM_COR_FIX_PTRN: fixed-pattern-noise correction (Mesa: "should always be enabled").
  bool fixed_pattern_correction = true;
  /// AM_CONF_MAP: the confidence map, kept in Frame::confidence.
  bool confidence_map = true;
  /// Pixels whose confidence is below this are invalid (0 keeps all); 0–65535.
  int min_confidence = 0;
  /// The library's read/write timeout (SR_SetTimeout), ms.
  int timeout_ms = 3000;
  /// Throws std::invalid_argument naming the field and its range.
  void Validate() const;
  /// The SR4000's integration-time byte for integration_time_ms.
  int IntegrationTimeByte() const;
};

class MesaSrCamera final : public Camera {
 public:
  /// Loads the library, opens the camera and applies the settings (each read back and
  /// compared). Throws std::runtime_error with one message for each failure: the library
  /// missing (the names tried and where), a symbol missing (which, in which file), no camera
  /// found, an open that fails (with the library's code), a setting the camera does not keep.
  explicit MesaSrCamera(const MesaSrOptions& options);
  ~MesaSrCamera() override;
  MesaSrCamera(const MesaSrCamera&) = delete;
  MesaSrCamera& operator=(const MesaSrCamera&) = delete;

  const CameraModel& model() const override;
  /// SR_Acquire then the images and SR_CoordTrfFlt, converted as above. Throws
  /// std::runtime_error when the acquire fails or times out, or an image is missing or of
  /// the wrong size or type.
  Frame Capture() override;
  /// The integration time last set and read back, ms.
  std::optional<double> integration_time_ms() const override;
  /// SR_SetIntegrationTime with the byte of `integration_time_ms` (0.3 ms + n × 0.1 ms),
  /// read back with SR_GetIntegrationTime. Throws std::invalid_argument outside 0.3–25.8 ms,
  /// std::runtime_error when the camera does not keep it.
  double SetIntegrationTime(double integration_time_ms) override;
  /// e.g. "SR4000 on USB (serial 0x4000002f), libmesasr 1.0.14.748 from /usr/lib/libmesasr.so".
  const std::string& description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tofarm::tof
