#pragma once
/// The part of Mesa Imaging's libmesasr C interface (Linux 1.0.14) that tofarm uses, declared
/// from the facts in ../shared/research/mesasr_api.md (§2–§5), not copied from Mesa's headers.
/// The live camera (mesasr_camera.h) looks these symbols up with dlsym; the test tree's fake
/// libmesasr exports them. Nothing here is linked against.

#include <cstdint>

namespace tofarm::tof::mesasr {

/// SRCAM: an opaque handle (a pointer to the library's CMesaDevice).
using Handle = void*;

/// struct _ImgEntry with natural alignment (24 bytes on x86-64; the 1.0.14 headers have no
/// pack pragma and the binary indexes the array with stride 24) (§2.1).
struct ImgEntry {
  int img_type;
  int data_type;
  void* data;
  std::uint16_t width;
  std::uint16_t height;
};
static_assert(sizeof(void*) != 8 || sizeof(ImgEntry) == 24, "ImgEntry must match libmesasr's layout");

// enum ImgType (§2.1).
inline constexpr int kImgDistance = 0;
inline constexpr int kImgAmplitude = 1;
inline constexpr int kImgConfidenceMap = 8;
// enum DataType: DT_USHORT.
inline constexpr int kDataUshort = 3;

// enum AcquireMode bits (§2.3).
inline constexpr int kModeFixedPatternCorrection = 0x0001;  // AM_COR_FIX_PTRN
inline constexpr int kModeConfidenceMap = 0x0100;           // AM_CONF_MAP
inline constexpr int kModeSoftwareTrigger = 0x0400;         // AM_SW_TRIGGER
inline constexpr int kModeDenoise = 0x0800;                 // AM_DENOISE_ANF

// enum ModulationFrq values an SR4000 accepts (§2.2), by position.
inline constexpr int kMf30MHz = 1;
inline constexpr int kMf15MHz = 6;
inline constexpr int kMf29MHz = 8;
inline constexpr int kMf31MHz = 9;
inline constexpr int kMf14_5MHz = 10;
inline constexpr int kMf15_5MHz = 11;
inline constexpr int kMfLast = 12;

/// The distance image's full scale: 0xFFFF is the unambiguous range c / (2 f) (§4.1); the
/// two least significant bits are reserved (not distance).
inline constexpr double kDistanceFullScale = 65535.0;
inline constexpr std::uint16_t kReservedBitsMask = 0x0003;

// The signatures (§3), as C function-pointer types.
extern "C" {
using OpenEthFn = int (*)(Handle* cam, const char* addr);
using OpenUsbFn = int (*)(Handle* cam, unsigned int serial);
using CloseFn = int (*)(Handle cam);
using SetTimeoutFn = void (*)(Handle cam, int ms);
using SetModeFn = int (*)(Handle cam, int mode);
using GetModeFn = int (*)(Handle cam);
using SetIntegrationTimeFn = int (*)(Handle cam, unsigned char int_time);
using GetIntegrationTimeFn = unsigned char (*)(Handle cam);
using SetAmplitudeThresholdFn = int (*)(Handle cam, unsigned short value);
using SetModulationFrequencyFn = int (*)(Handle cam, int frequency);
using GetModulationFrequencyFn = int (*)(Handle cam);
using SetAutoExposureFn = int (*)(Handle cam, unsigned char min_int_time, unsigned char max_int_time,
                                  unsigned char percent_over_pos, unsigned char desired_pos);
using AcquireFn = int (*)(Handle cam);
using GetRowsFn = unsigned int (*)(Handle cam);
using GetColsFn = unsigned int (*)(Handle cam);
using GetImageListFn = int (*)(Handle cam, ImgEntry** entries);
using CoordTrfFltFn = int (*)(Handle cam, float* x, float* y, float* z, int pitch_x, int pitch_y, int pitch_z);
using ReadSerialFn = unsigned int (*)(Handle cam);
using GetDeviceStringFn = int (*)(Handle cam, char* buf, int buflen);
using GetVersionFn = int (*)(unsigned short version[4]);
}

}  // namespace tofarm::tof::mesasr
