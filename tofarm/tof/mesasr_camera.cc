#include "tofarm/tof/mesasr_camera.h"

#include <dlfcn.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "tofarm/tof/mesasr_abi.h"

namespace tofarm::tof {
namespace {

constexpr double kSpeedOfLight_m_per_s = 299792458.0;

struct Frequency {
  double hz;
  int code;
};
// The SR4000's calibrated frequencies (mesasr_api.md §2.2; 60 and 10 MHz are Mesa-internal).
constexpr Frequency kFrequencies[] = {{29e6, mesasr::kMf29MHz},   {30e6, mesasr::kMf30MHz},
                                      {31e6, mesasr::kMf31MHz},   {14.5e6, mesasr::kMf14_5MHz},
                                      {15e6, mesasr::kMf15MHz},   {15.5e6, mesasr::kMf15_5MHz}};

std::optional<int> FrequencyCode(double hz) {
  for (const Frequency& f : kFrequencies) {
    if (std::abs(f.hz - hz) < 1.0) return f.code;
  }
  return std::nullopt;
}

std::string Hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

void MesaSrOptions::Validate() const {
  if (link == Link::kEthernet && address.empty()) {
    throw std::invalid_argument("SR4000 options: an Ethernet camera needs its address");
  }
  if (!(integration_time_ms >= kSr4000MinIntegrationTimeMs - 1e-9 &&
        integration_time_ms <= kSr4000MaxIntegrationTimeMs + 1e-9)) {
    throw std::invalid_argument("SR4000 options: integration_time_ms " + std::to_string(integration_time_ms) +
                                " is outside 0.3-25.8 ms");
  }
  if (!FrequencyCode(modulation_frequency_hz)) {
    throw std::invalid_argument("SR4000 options: modulation_frequency_hz " + std::to_string(modulation_frequency_hz) +
                                " is not one of 29, 30, 31, 14.5, 15, 15.5 MHz");
  }
  if (amplitude_threshold_counts < 0 || amplitude_threshold_counts > 65535) {
    throw std::invalid_argument("SR4000 options: amplitude_threshold_counts must be in 0-65535");
  }
  if (min_confidence < 0 || min_confidence > 65535) {
    throw std::invalid_argument("SR4000 options: min_confidence must be in 0-65535");
  }
  if (min_confidence > 0 && !confidence_map) {
    throw std::invalid_argument("SR4000 options: min_confidence needs confidence_map");
  }
  if (timeout_ms < 1 || timeout_ms > 60000) {
    throw std::invalid_argument("SR4000 options: timeout_ms must be in 1-60000");
  }
}

int MesaSrOptions::IntegrationTimeByte() const { return Sr4000IntegrationTimeByte(integration_time_ms); }

struct MesaSrCamera::Impl {
  MesaSrOptions options;
  void* library = nullptr;
  std::string library_name;
  mesasr::Handle cam = nullptr;
  std::optional<CameraModel> model;
  std::string description;
  int width = 0, height = 0;

  mesasr::CloseFn close = nullptr;
  mesasr::AcquireFn acquire = nullptr;
  mesasr::GetImageListFn get_image_list = nullptr;
  mesasr::CoordTrfFltFn coord_trf_flt = nullptr;
  mesasr::SetIntegrationTimeFn set_integration_time = nullptr;
  mesasr::GetIntegrationTimeFn get_integration_time = nullptr;
  int integration_byte = 0;

  // SR_SetIntegrationTime, read back with SR_GetIntegrationTime.
  void SetIntegrationByte(int byte) {
    if (set_integration_time(cam, static_cast<unsigned char>(byte)) <= 0 || get_integration_time(cam) != byte) {
      throw std::runtime_error("SR4000: the camera did not take the integration time " +
                               std::to_string(Sr4000IntegrationTimeMs(byte)) + " ms");
    }
    integration_byte = byte;
  }

  template <typename Fn>
  Fn Symbol(const char* name) {
    ::dlerror();
    void* p = ::dlsym(library, name);
    if (p == nullptr) {
      throw std::runtime_error("SR4000: " + library_name + " has no symbol " + name +
                               " (not Mesa's libmesasr 1.0.14?)");
    }
    return reinterpret_cast<Fn>(p);
  }

  void Load() {
    std::vector<std::string> names;
    if (options.library.empty()) {
      names = {"libmesasr.so", "libmesasr.so.1.0.14"};
    } else {
      names = {options.library};
    }
    std::string errors;
    for (const std::string& name : names) {
      library = ::dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (library != nullptr) {
        library_name = name;
        return;
      }
      const char* e = ::dlerror();
      errors += "\n  " + name + ": " + (e ? e : "not loadable");
    }
    throw std::runtime_error(
        "SR4000: cannot load Mesa's libmesasr (" +
        std::string(options.library.empty()
                        ? "looked for libmesasr.so and libmesasr.so.1.0.14 in the dynamic loader's path: "
                          "LD_LIBRARY_PATH, the ld.so cache, /usr/lib; install Mesa's libmesasr package"
                        : "the library given") +
        "):" + errors);
  }
};

MesaSrCamera::MesaSrCamera(const MesaSrOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Validate();
  Impl& m = *impl_;
  m.options = options;
  m.Load();
  try {
    // Every symbol is looked up before the camera is touched, so a wrong library fails cleanly.
    const auto open_eth = m.Symbol<mesasr::OpenEthFn>("SR_OpenETH");
    const auto open_usb = m.Symbol<mesasr::OpenUsbFn>("SR_OpenUSB");
    m.close = m.Symbol<mesasr::CloseFn>("SR_Close");
    const auto set_timeout = m.Symbol<mesasr::SetTimeoutFn>("SR_SetTimeout");
    const auto set_mode = m.Symbol<mesasr::SetModeFn>("SR_SetMode");
    const auto get_mode = m.Symbol<mesasr::GetModeFn>("SR_GetMode");
    m.set_integration_time = m.Symbol<mesasr::SetIntegrationTimeFn>("SR_SetIntegrationTime");
    m.get_integration_time = m.Symbol<mesasr::GetIntegrationTimeFn>("SR_GetIntegrationTime");
    const auto set_amp = m.Symbol<mesasr::SetAmplitudeThresholdFn>("SR_SetAmplitudeThreshold");
    const auto set_freq = m.Symbol<mesasr::SetModulationFrequencyFn>("SR_SetModulationFrequency");
    const auto get_freq = m.Symbol<mesasr::GetModulationFrequencyFn>("SR_GetModulationFrequency");
    const auto set_ae = m.Symbol<mesasr::SetAutoExposureFn>("SR_SetAutoExposure");
    m.acquire = m.Symbol<mesasr::AcquireFn>("SR_Acquire");
    const auto get_rows = m.Symbol<mesasr::GetRowsFn>("SR_GetRows");
    const auto get_cols = m.Symbol<mesasr::GetColsFn>("SR_GetCols");
    m.get_image_list = m.Symbol<mesasr::GetImageListFn>("SR_GetImageList");
    m.coord_trf_flt = m.Symbol<mesasr::CoordTrfFltFn>("SR_CoordTrfFlt");
    const auto read_serial = m.Symbol<mesasr::ReadSerialFn>("SR_ReadSerial");
    const auto get_version = m.Symbol<mesasr::GetVersionFn>("SR_GetVersion");

    const bool eth = options.link == MesaSrOptions::Link::kEthernet;
    const std::string where = eth ? "at " + options.address
                                  : std::string("on USB") +
                                        (options.usb_serial ? " with serial " + Hex(options.usb_serial) : "");
    // Opens return the number of cameras opened: 0 none found, negative a failure (§3.1).
    const int opened = eth ? open_eth(&m.cam, options.address.c_str()) : open_usb(&m.cam, options.usb_serial);
    if (opened == 0 || (opened > 0 && m.cam == nullptr)) {
      m.cam = nullptr;
      throw std::runtime_error("SR4000: no camera found " + where +
                               " (check its power and cable" + (eth ? ", and that the address is right)" : ")"));
    }
    if (opened < 0) {
      m.cam = nullptr;
      throw std::runtime_error("SR4000: opening the camera " + where + " failed (" +
                               std::string(eth ? "SR_OpenETH" : "SR_OpenUSB") + " returned " +
                               std::to_string(opened) + ")");
    }
    set_timeout(m.cam, options.timeout_ms);
    int mode = mesasr::kModeSoftwareTrigger;  // each SR_Acquire integrates a new frame
    if (options.fixed_pattern_correction) mode |= mesasr::kModeFixedPatternCorrection;
    if (options.confidence_map) mode |= mesasr::kModeConfidenceMap;
    const int frequency = *FrequencyCode(options.modulation_frequency_hz);
    const int int_byte = options.IntegrationTimeByte();
    // Setters report bytes exchanged or 0 / negative (§5); every setting is read back.
    if (set_mode(m.cam, mode) < 0 || get_mode(m.cam) != mode) {
      throw std::runtime_error("SR4000: the camera did not take the acquire mode " + Hex(static_cast<std::uint32_t>(mode)));
    }
    set_ae(m.cam, 0xFF, 0, 0, 0);  // auto exposure off: the integration time stays as set
    if (set_freq(m.cam, frequency) < 0 || get_freq(m.cam) != frequency) {
      throw std::runtime_error("SR4000: the camera did not take the modulation frequency " +
                               std::to_string(options.modulation_frequency_hz / 1e6) + " MHz");
    }
    m.SetIntegrationByte(int_byte);
    if (set_amp(m.cam, static_cast<unsigned short>(options.amplitude_threshold_counts)) <= 0) {
      throw std::runtime_error("SR4000: the camera did not take the amplitude threshold");
    }
    m.height = static_cast<int>(get_rows(m.cam));
    m.width = static_cast<int>(get_cols(m.cam));
    CameraConfig config = Sr4000Config();
    if (m.width != config.intrinsics.width || m.height != config.intrinsics.height) {
      throw std::runtime_error("SR4000: the camera reports " + std::to_string(m.width) + " x " +
                               std::to_string(m.height) + " pixels, not the SR4000's 176 x 144");
    }
    config.modulation_frequency_hz = options.modulation_frequency_hz;
    m.model.emplace(config);
    unsigned short v[4] = {0, 0, 0, 0};
    get_version(v);
    m.description = "SR4000 " + where + " (serial " + Hex(read_serial(m.cam)) + "), libmesasr " +
                    std::to_string(v[3]) + "." + std::to_string(v[2]) + "." + std::to_string(v[1]) + "." +
                    std::to_string(v[0]) + " from " + m.library_name;
  } catch (...) {
    if (m.cam != nullptr && m.close != nullptr) m.close(m.cam);
    ::dlclose(m.library);
    throw;
  }
}

MesaSrCamera::~MesaSrCamera() {
  if (impl_->cam != nullptr) impl_->close(impl_->cam);
  if (impl_->library != nullptr) ::dlclose(impl_->library);
}

const CameraModel& MesaSrCamera::model() const { return *impl_->model; }

const std::string& MesaSrCamera::description() const { return impl_->description; }

std::optional<double> MesaSrCamera::integration_time_ms() const {
  return Sr4000IntegrationTimeMs(impl_->integration_byte);
}

double MesaSrCamera::SetIntegrationTime(double integration_time_ms) {
  impl_->SetIntegrationByte(Sr4000IntegrationTimeByte(integration_time_ms));
  return Sr4000IntegrationTimeMs(impl_->integration_byte);
}

Frame MesaSrCamera::Capture() {
  Impl& m = *impl_;
  const int bytes = m.acquire(m.cam);
  if (bytes <= 0) {
    throw std::runtime_error("SR4000: no frame within the " + std::to_string(m.options.timeout_ms) +
                             " ms timeout, or the acquire failed (SR_Acquire returned " + std::to_string(bytes) +
                             "); check the camera's cable and power");
  }
  const double timestamp_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  mesasr::ImgEntry* entries = nullptr;
  const int count = m.get_image_list(m.cam, &entries);
  const int n = m.width * m.height;
  auto image = [&](int type, const char* what) -> const std::uint16_t* {
    for (int k = 0; k < count && entries != nullptr; ++k) {
      const mesasr::ImgEntry& e = entries[k];
      if (e.img_type != type) continue;
      if (e.data_type != mesasr::kDataUshort || e.width != m.width || e.height != m.height || e.data == nullptr) {
        throw std::runtime_error(std::string("SR4000: the ") + what + " image is not " + std::to_string(m.width) +
                                 " x " + std::to_string(m.height) + " unsigned 16-bit values");
      }
      return static_cast<const std::uint16_t*>(e.data);
    }
    throw std::runtime_error(std::string("SR4000: the camera sent no ") + what + " image (" +
                             std::to_string(count) + " images)");
  };
  const std::uint16_t* raw_distance = image(mesasr::kImgDistance, "distance");
  const std::uint16_t* raw_amplitude = image(mesasr::kImgAmplitude, "amplitude");
  const std::uint16_t* raw_confidence = m.options.confidence_map ? image(mesasr::kImgConfidenceMap, "confidence") : nullptr;
  std::vector<float> x(static_cast<std::size_t>(n)), y(x.size()), z(x.size());
  if (m.coord_trf_flt(m.cam, x.data(), y.data(), z.data(), sizeof(float), sizeof(float), sizeof(float)) < 0) {
    throw std::runtime_error("SR4000: the coordinate transform (SR_CoordTrfFlt) failed");
  }

  Frame f;
  f.Resize(m.width, m.height);
  f.timestamp_s = timestamp_s;
  if (raw_confidence) f.confidence.resize(static_cast<std::size_t>(n));
  const double range_per_count =
      kSpeedOfLight_m_per_s / (2.0 * m.options.modulation_frequency_hz) / mesasr::kDistanceFullScale;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    f.amplitude[k] = static_cast<float>(raw_amplitude[i]);
    f.offset[k] = nan;
    if (raw_confidence) f.confidence[k] = static_cast<float>(raw_confidence[i]);
    const std::uint16_t d = static_cast<std::uint16_t>(raw_distance[i] & ~mesasr::kReservedBitsMask);
    if (d == 0) {  // under the amplitude threshold
      f.flags[k] = kPixelLowAmplitude;
      continue;
    }
    if (raw_confidence && raw_confidence[i] < m.options.min_confidence) continue;
    const float zc = z[k];
    if (!std::isfinite(x[k]) || !std::isfinite(y[k]) || !(zc > 0)) continue;
    f.x[k] = -x[k];
    f.y[k] = -y[k];
    f.z[k] = zc;
    f.distance[k] = static_cast<float>(d * range_per_count);
    f.flags[k] = kPixelValid;
  }
  return f;
}

}  // namespace tofarm::tof
