// A fake libmesasr for the tests: a shared library exporting the C symbols MesaSrCamera looks
// up, serving simulated SR4000 frames in the camera's conventions (mesasr_api.md): 176 x 144,
// distance | amplitude | confidence as unsigned 16-bit images in one library-owned buffer,
// the distance 0xFFFF = c / (2 f) with the two low bits reserved (set to 01 here, so a
// driver that does not clear them is off), and SR_CoordTrfFlt in the SR4000's axes (x left,
// y up, z forward, m), computed from the current distance buffer with arbitrary pitches.
//
// The scene: a wall 1.2 m in front of the camera (z = 1.2 m in frame C), amplitude 1000, with
// a bright disc (amplitude 20000, radius 30 mm) centred at x_C = 0.10 m (right), y_C = −0.05 m
// (up), and a dark band (amplitude 50) in the ten leftmost columns. Those amplitudes are at the
// default integration time of 3.3 ms; they scale with the time set (SR_SetIntegrationTime's
// byte n: 0.3 + 0.1 n ms) and clip at 65535.
//
// The environment variable FAKE_MESASR picks a failure, read when a camera is opened:
// "no-camera" (opens return 0), "open-fails" (opens return −1), "acquire-timeout"
// (SR_Acquire returns −1 after the timeout, at most 50 ms). Built twice: the second copy,
// with FAKE_MESASR_WITHOUT_ACQUIRE, lacks SR_Acquire.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "tofarm/tof/mesasr_abi.h"

namespace {

using tofarm::tof::mesasr::ImgEntry;

constexpr int kWidth = 176, kHeight = 144;
constexpr double kPi = 3.14159265358979323846;

struct FakeCamera {
  int mode = 0;
  int frequency_code = tofarm::tof::mesasr::kMf30MHz;
  unsigned char integration = 0;
  unsigned short amplitude_threshold = 0;
  int timeout_ms = 3000;
  bool acquire_times_out = false;
  std::uint32_t serial = 0x4000002f;
  std::vector<std::uint16_t> buffer = std::vector<std::uint16_t>(3 * kWidth * kHeight, 0);
  ImgEntry entries[3] = {};
  int image_count = 2;
};

double FrequencyHz(int code) {
  switch (code) {
    case tofarm::tof::mesasr::kMf29MHz: return 29e6;
    case tofarm::tof::mesasr::kMf30MHz: return 30e6;
    case tofarm::tof::mesasr::kMf31MHz: return 31e6;
    case tofarm::tof::mesasr::kMf14_5MHz: return 14.5e6;
    case tofarm::tof::mesasr::kMf15MHz: return 15e6;
    case tofarm::tof::mesasr::kMf15_5MHz: return 15.5e6;
    default: return 0;
  }
}

double RangeM(const FakeCamera& c) { return 299792458.0 / (2.0 * FrequencyHz(c.frequency_code)); }

// The pixel's unit ray in frame C (x right, y down, z forward): the SR4000 preset's pinhole.
void Ray(int u, int v, double& rx, double& ry, double& rz) {
  const double fx = 88.0 / std::tan(21.8 * kPi / 180.0), fy = 72.0 / std::tan(17.3 * kPi / 180.0);
  const double a = (u - 87.5) / fx, b = (v - 71.5) / fy;
  const double norm = std::sqrt(a * a + b * b + 1.0);
  rx = a / norm;
  ry = b / norm;
  rz = 1.0 / norm;
}

[[maybe_unused]] void Render(FakeCamera& c) {
  const int n = kWidth * kHeight;
  std::uint16_t* distance = c.buffer.data();
  std::uint16_t* amplitude = distance + n;
  std::uint16_t* confidence = amplitude + n;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const int i = v * kWidth + u;
      double rx, ry, rz;
      Ray(u, v, rx, ry, rz);
      const double t = 1.2 / rz;  // the wall z = 1.2 m
      const double px = rx * t, py = ry * t;
      double a = 1000;
      if (std::hypot(px - 0.10, py + 0.05) < 0.03) a = 20000;
      if (u < 10) a = 50;
      const double integration_ms = 0.3 + 0.1 * c.integration;
      const double counts = std::min(a * integration_ms / 3.3, 65535.0);
      amplitude[i] = static_cast<std::uint16_t>(counts);
      confidence[i] = a >= 1000 ? 0xFFFF : 0x1000;
      if (counts < c.amplitude_threshold) {
        distance[i] = 0;
        continue;
      }
      const long raw = std::lround(t / RangeM(c) * 65535.0);
      distance[i] = static_cast<std::uint16_t>((raw & ~3L) | 1);
    }
  }
}

void Layout(FakeCamera& c) {
  const int n = kWidth * kHeight;
  const int types[3] = {tofarm::tof::mesasr::kImgDistance, tofarm::tof::mesasr::kImgAmplitude,
                        tofarm::tof::mesasr::kImgConfidenceMap};
  c.image_count = (c.mode & tofarm::tof::mesasr::kModeConfidenceMap) ? 3 : 2;
  for (int k = 0; k < 3; ++k) {
    c.entries[k] = ImgEntry{types[k], tofarm::tof::mesasr::kDataUshort, c.buffer.data() + k * n,
                            static_cast<std::uint16_t>(kWidth), static_cast<std::uint16_t>(kHeight)};
  }
}

FakeCamera* Cam(void* handle) { return static_cast<FakeCamera*>(handle); }

int Open(void** cam, std::uint32_t serial) {
  if (cam == nullptr) return -1;
  const char* mode = std::getenv("FAKE_MESASR");
  const std::string m = mode ? mode : "";
  if (m == "no-camera") return 0;
  if (m == "open-fails") return -1;
  auto* c = new FakeCamera;
  c->acquire_times_out = m == "acquire-timeout";
  if (serial != 0) c->serial = serial;
  Layout(*c);
  *cam = c;
  return 1;
}

}  // namespace

#define FAKE_API extern "C" __attribute__((visibility("default")))

FAKE_API int SR_OpenETH(void** cam, const char* addr) { return addr ? Open(cam, 0) : -1; }
FAKE_API int SR_OpenUSB(void** cam, unsigned int serial) { return Open(cam, serial); }
FAKE_API int SR_Close(void* cam) {
  if (cam == nullptr) return -1;
  delete Cam(cam);
  return 0;
}
FAKE_API void SR_SetTimeout(void* cam, int ms) {
  if (cam) Cam(cam)->timeout_ms = ms;
}
FAKE_API int SR_SetMode(void* cam, int mode) {
  if (cam == nullptr) return -1;
  Cam(cam)->mode = mode;
  Layout(*Cam(cam));
  return 0;
}
FAKE_API int SR_GetMode(void* cam) { return cam ? Cam(cam)->mode : -1; }
FAKE_API int SR_SetIntegrationTime(void* cam, unsigned char t) {
  if (cam == nullptr) return 0;
  Cam(cam)->integration = t;
  return 2;
}
FAKE_API unsigned char SR_GetIntegrationTime(void* cam) { return cam ? Cam(cam)->integration : 0; }
FAKE_API int SR_SetAmplitudeThreshold(void* cam, unsigned short v) {
  if (cam == nullptr) return 0;
  Cam(cam)->amplitude_threshold = v;
  return 4;
}
FAKE_API unsigned short SR_GetAmplitudeThreshold(void* cam) { return cam ? Cam(cam)->amplitude_threshold : 0; }
FAKE_API int SR_SetModulationFrequency(void* cam, int code) {
  if (cam == nullptr) return 0;
  if (FrequencyHz(code) == 0) return -1;
  Cam(cam)->frequency_code = code;
  return 0;
}
FAKE_API int SR_GetModulationFrequency(void* cam) {
  return cam ? Cam(cam)->frequency_code : tofarm::tof::mesasr::kMfLast;
}
FAKE_API int SR_SetAutoExposure(void* cam, unsigned char, unsigned char, unsigned char, unsigned char) {
  return cam ? 0 : 0;
}
#ifndef FAKE_MESASR_WITHOUT_ACQUIRE
FAKE_API int SR_Acquire(void* cam) {
  if (cam == nullptr) return -1;
  FakeCamera& c = *Cam(cam);
  if (c.acquire_times_out) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::min(c.timeout_ms, 50)));
    return -1;
  }
  Render(c);
  return c.image_count * kWidth * kHeight * 2;
}
#endif
FAKE_API unsigned int SR_GetRows(void* cam) { return cam ? kHeight : 0; }
FAKE_API unsigned int SR_GetCols(void* cam) { return cam ? kWidth : 0; }
FAKE_API int SR_GetImageList(void* cam, ImgEntry** entries) {
  if (cam == nullptr) return 0;
  if (entries) *entries = Cam(cam)->entries;
  return Cam(cam)->image_count;
}
FAKE_API void* SR_GetImage(void* cam, unsigned char idx) {
  if (cam == nullptr || idx >= Cam(cam)->image_count) return nullptr;
  return Cam(cam)->entries[idx].data;
}
FAKE_API int SR_CoordTrfFlt(void* cam, float* x, float* y, float* z, int pitch_x, int pitch_y, int pitch_z) {
  if (cam == nullptr || z == nullptr) return -1;
  const FakeCamera& c = *Cam(cam);
  const std::uint16_t* distance = c.buffer.data();
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const int i = v * kWidth + u;
      const double r = (distance[i] & ~3) / 65535.0 * RangeM(c);
      double rx, ry, rz;
      Ray(u, v, rx, ry, rz);
      // The SR4000's axes: x left, y up, z forward.
      if (x) *reinterpret_cast<float*>(reinterpret_cast<char*>(x) + i * pitch_x) = static_cast<float>(-rx * r);
      if (y) *reinterpret_cast<float*>(reinterpret_cast<char*>(y) + i * pitch_y) = static_cast<float>(-ry * r);
      *reinterpret_cast<float*>(reinterpret_cast<char*>(z) + i * pitch_z) = static_cast<float>(rz * r);
    }
  }
  return 0;
}
FAKE_API unsigned int SR_ReadSerial(void* cam) { return cam ? Cam(cam)->serial : 0xFFFFFFFFu; }
FAKE_API int SR_GetDeviceString(void* cam, char* buf, int buflen) {
  if (cam == nullptr) return -1;
  if (buf == nullptr || buflen <= 0) return 0;
  std::strncpy(buf, "fake libmesasr", static_cast<std::size_t>(buflen) - 1);
  buf[buflen - 1] = '\0';
  return static_cast<int>(std::strlen(buf));
}
FAKE_API int SR_GetVersion(unsigned short version[4]) {
  // {build, patch, minor, major}, printed major.minor.patch.build.
  version[0] = 748;
  version[1] = 14;
  version[2] = 0;
  version[3] = 1;
  return 0;
}
