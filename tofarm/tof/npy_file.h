#pragma once
/// NumPy's .npy format (version 1.0, https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html)
/// for one image: a C-ordered (row-major) array of shape (height, width), little-endian
/// float32 (`<f4`), uint16 (`<u2`) or uint8 (`|u1`). Lossless (the values' bits are stored
/// as they are, NaN included); `numpy.load`, MATLAB's readNPY and Julia's NPZ.jl read it.
/// docs/formats.md describes where tofarm uses it.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace tofarm::tof {

/// The bytes of a .npy file holding `values` as a (height, width) array.
/// Throws std::invalid_argument when values.size() != height · width.
std::string EncodeNpy(const std::vector<float>& values, int height, int width);
std::string EncodeNpy(const std::vector<std::uint16_t>& values, int height, int width);
std::string EncodeNpy(const std::vector<std::uint8_t>& values, int height, int width);

/// Reads a .npy file's bytes (`name` is used in messages) that must hold a (height, width)
/// C-ordered array of the element type of `out`. Throws std::invalid_argument naming `name`
/// and what was wrong (not a .npy file, another type or shape, Fortran order, truncated).
void DecodeNpy(std::string_view bytes, const std::string& name, int height, int width,
               std::vector<float>& out);
void DecodeNpy(std::string_view bytes, const std::string& name, int height, int width,
               std::vector<std::uint16_t>& out);
void DecodeNpy(std::string_view bytes, const std::string& name, int height, int width,
               std::vector<std::uint8_t>& out);

}  // namespace tofarm::tof
