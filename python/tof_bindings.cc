// tofarm::tof in Python: frames, raw captures, the camera model, demodulation and the file
// readers. Images are NumPy views of the C++ vectors (no copy); see docs/python.md.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "python/bindings.h"
#include "tofarm/tof/amcw.h"
#include "tofarm/tof/frame.h"
#include "tofarm/tof/raw_captures_file.h"
#include "tofarm/tof/sr4000_file.h"

namespace tofarm::python {
namespace {

using tof::Frame;
using tof::RawCaptures;

// A frame's image as a view owned by the Python frame `self`.
template <typename T>
py::object FrameImage(py::object self, std::vector<T> Frame::*member) {
  Frame& f = self.cast<Frame&>();
  return ImageView(f.*member, f.height, f.width, self);
}

// One capture array checked and copied into `out` (RawCaptures owns std::vectors, so arrays
// from Python are copied once; 50 KB a capture for the SR4000).
void CopyCapture(const py::array& array, int k, int& width, int& height,
                 std::vector<std::uint16_t>& out) {
  const std::string name = "demodulate: c" + std::to_string(k);
  if (!py::dtype::of<std::uint16_t>().is(array.dtype()) || array.ndim() != 2) {
    throw std::invalid_argument(name + ": expected a 2-D uint16 array (height × width), got " +
                                std::string(py::str(array.dtype())) + " with " +
                                std::to_string(array.ndim()) + " dimension(s)");
  }
  const int h = static_cast<int>(array.shape(0)), w = static_cast<int>(array.shape(1));
  if (k == 0) {
    width = w;
    height = h;
  } else if (w != width || h != height) {
    throw std::invalid_argument(name + ": shape (" + std::to_string(h) + ", " + std::to_string(w) +
                                ") differs from c0's (" + std::to_string(height) + ", " +
                                std::to_string(width) + ")");
  }
  const auto c = py::array_t<std::uint16_t, py::array::c_style>::ensure(array);
  out.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  std::memcpy(out.data(), c.data(), out.size() * sizeof(std::uint16_t));
}

const tof::CameraModel& CameraOrSr4000(const tof::CameraModel* camera) {
  return camera ? *camera : Sr4000Camera();
}

// Demodulates into `out` when given (its buffers reused), into a new frame otherwise.
py::object DemodulateInto(const RawCaptures& captures, const tof::CameraModel* camera,
                          py::object out) {
  const tof::CameraModel& model = CameraOrSr4000(camera);
  if (out.is_none()) {
    auto frame = std::make_unique<Frame>();
    {
      py::gil_scoped_release release;
      tof::Demodulate(captures, model, *frame);
    }
    return py::cast(std::move(frame));
  }
  Frame& frame = out.cast<Frame&>();
  if (frame.pixel_count() != 0 &&
      (frame.width != captures.width || frame.height != captures.height)) {
    // Resizing would leave NumPy views of the old buffers dangling.
    throw std::invalid_argument("demodulate: out: a frame of " + std::to_string(frame.width) + "×" +
                                std::to_string(frame.height) + " px cannot take " +
                                std::to_string(captures.width) + "×" +
                                std::to_string(captures.height) + " px captures");
  }
  {
    py::gil_scoped_release release;
    tof::Demodulate(captures, model, frame);
  }
  return out;
}

}  // namespace

void BindTof(py::module_& m) {
  py::class_<tof::CameraModel>(
      m, "CameraModel", "A range camera's geometry and processing settings (tof::CameraModel).")
      .def_static(
          "sr4000", [] { return tof::CameraModel(tof::Sr4000Config()); },
          "The SR4000 preset: 176 × 144 px, 30 MHz modulation.")
      .def_property_readonly("name", [](const tof::CameraModel& c) { return c.config().name; })
      .def_property_readonly("width", &tof::CameraModel::width)
      .def_property_readonly("height", &tof::CameraModel::height)
      .def_property_readonly(
          "modulation_frequency_hz",
          [](const tof::CameraModel& c) { return c.config().modulation_frequency_hz; })
      .def_property_readonly(
          "unambiguous_range",
          [](const tof::CameraModel& c) { return c.config().UnambiguousRange(); },
          "c / (2 f_mod), m.")
      .def("__repr__", [](const tof::CameraModel& c) {
        return "<tofarm.CameraModel " + c.config().name + " " + std::to_string(c.width()) + "×" +
               std::to_string(c.height()) + ">";
      });

  py::class_<RawCaptures>(m, "RawCaptures",
                          "The four phase-stepped captures C0..C3 of one AMCW frame, counts. "
                          "c0..c3 are uint16 (height, width) views of the C++ images.")
      .def_readonly("width", &RawCaptures::width)
      .def_readonly("height", &RawCaptures::height)
      .def_property_readonly("c0",
                             [](py::object self) {
                               RawCaptures& r = self.cast<RawCaptures&>();
                               return ImageView(r.c[0], r.height, r.width, self);
                             })
      .def_property_readonly("c1",
                             [](py::object self) {
                               RawCaptures& r = self.cast<RawCaptures&>();
                               return ImageView(r.c[1], r.height, r.width, self);
                             })
      .def_property_readonly("c2",
                             [](py::object self) {
                               RawCaptures& r = self.cast<RawCaptures&>();
                               return ImageView(r.c[2], r.height, r.width, self);
                             })
      .def_property_readonly("c3",
                             [](py::object self) {
                               RawCaptures& r = self.cast<RawCaptures&>();
                               return ImageView(r.c[3], r.height, r.width, self);
                             })
      .def("__repr__", [](const RawCaptures& r) {
        return "<tofarm.RawCaptures " + std::to_string(r.width) + "×" + std::to_string(r.height) +
               ">";
      });

  py::class_<Frame>(m, "Frame",
                    "A processed frame (tof::Frame): float32 (height, width) views of the C++ "
                    "images, shared, not copied. amplitude and offset in counts; distance (radial) "
                    "and x, y, z in frame C (x right, y down, z forward) in metres, NaN where "
                    "invalid; flags the PixelFlag bits (1 valid, 2 saturated, 4 low amplitude).")
      .def_readonly("width", &Frame::width)
      .def_readonly("height", &Frame::height)
      .def_readonly("timestamp_s", &Frame::timestamp_s)
      .def_property_readonly("amplitude",
                             [](py::object s) { return FrameImage(s, &Frame::amplitude); })
      .def_property_readonly("offset", [](py::object s) { return FrameImage(s, &Frame::offset); })
      .def_property_readonly("distance",
                             [](py::object s) { return FrameImage(s, &Frame::distance); })
      .def_property_readonly("x", [](py::object s) { return FrameImage(s, &Frame::x); })
      .def_property_readonly("y", [](py::object s) { return FrameImage(s, &Frame::y); })
      .def_property_readonly("z", [](py::object s) { return FrameImage(s, &Frame::z); })
      .def_property_readonly("flags", [](py::object s) { return FrameImage(s, &Frame::flags); })
      .def_property_readonly(
          "valid",
          [](const Frame& f) {
            // A bool image computed from flags (a new array, not a view).
            py::array_t<bool> valid({f.height, f.width});
            bool* v = valid.mutable_data();
            for (int i = 0; i < f.pixel_count(); ++i) v[i] = f.valid(i);
            return valid;
          },
          "bool (height, width): flags & 1 (a new array).")
      .def_property_readonly(
          "confidence", [](py::object s) { return FrameImage(s, &Frame::confidence); },
          "The camera's confidence (SR4000 files: 0–7), or None.")
      .def_property_readonly("averaged", &Frame::averaged)
      .def_property_readonly(
          "count", [](py::object s) { return FrameImage(s, &Frame::count); },
          "Averaged frames: valid samples per pixel (uint16), else None.")
      .def_property_readonly("distance_std",
                             [](py::object s) { return FrameImage(s, &Frame::distance_std); })
      .def_property_readonly("x_std", [](py::object s) { return FrameImage(s, &Frame::x_std); })
      .def_property_readonly("y_std", [](py::object s) { return FrameImage(s, &Frame::y_std); })
      .def_property_readonly("z_std", [](py::object s) { return FrameImage(s, &Frame::z_std); })
      .def_property_readonly("amplitude_std",
                             [](py::object s) { return FrameImage(s, &Frame::amplitude_std); })
      .def("__repr__", [](const Frame& f) {
        return "<tofarm.Frame " + std::to_string(f.width) + "×" + std::to_string(f.height) +
               (f.averaged() ? " averaged>" : ">");
      });

  m.def(
      "demodulate",
      [](const RawCaptures& captures, const tof::CameraModel* camera, py::object out) {
        return DemodulateInto(captures, camera, std::move(out));
      },
      py::arg("captures"), py::arg("camera") = nullptr, py::arg("out") = py::none(),
      "Eq. 1–4 on raw captures (no copy of the captures): a Frame with amplitude, offset, "
      "distance, x, y, z and flags. camera: a CameraModel (default: the SR4000). out: a Frame "
      "to reuse (its buffers are overwritten), else a new one. The GIL is released.");
  m.def(
      "demodulate",
      [](const py::array& c0, const py::array& c1, const py::array& c2, const py::array& c3,
         const tof::CameraModel* camera, py::object out) {
        RawCaptures captures;
        const py::array arrays[4] = {c0, c1, c2, c3};
        for (int k = 0; k < 4; ++k) {
          CopyCapture(arrays[k], k, captures.width, captures.height, captures.c[k]);
        }
        return DemodulateInto(captures, camera, std::move(out));
      },
      py::arg("c0"), py::arg("c1"), py::arg("c2"), py::arg("c3"), py::arg("camera") = nullptr,
      py::arg("out") = py::none(),
      "As demodulate(captures) from four 2-D uint16 arrays (copied once into C++ images). "
      "Throws ValueError for another dtype or shape, or a size other than the camera's.");

  m.def("read_sr4000", &tof::ReadSr4000File, py::arg("path"),
        "Reads a SwissRangerViewer text frame (.dat) into a Frame in C (x right, y down), m. "
        "RuntimeError naming the file, block, row and column on a bad file.");
  m.def(
      "read_raw_captures",
      [](const std::vector<std::filesystem::path>& paths) {
        if (paths.size() != 4) {
          throw std::invalid_argument(
              "read_raw_captures: expected four paths (C0, C1, C2, C3), got " +
              std::to_string(paths.size()));
        }
        return tof::ReadRawCaptures({paths[0], paths[1], paths[2], paths[3]});
      },
      py::arg("paths"), "Reads four 16-bit greyscale PNGs (C0..C3) into RawCaptures.");
  m.def(
      "average_frames",
      [](const std::vector<const Frame*>& frames) {
        std::vector<Frame> copies;
        copies.reserve(frames.size());
        for (const Frame* f : frames) copies.push_back(*f);
        py::gil_scoped_release release;
        return tof::AverageFrames(copies);
      },
      py::arg("frames"),
      "Pixel-by-pixel average ignoring NaN samples, with counts and standard deviations.");
}

}  // namespace tofarm::python
