#include "tofarm/tof/npy_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace tofarm::tof {
namespace {

std::string ErrorOf(const std::string& bytes, int height, int width) {
  std::vector<float> out;
  try {
    DecodeNpy(bytes, "z.npy", height, width, out);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(NpyFileTest, HeaderIsNumpys) {
  // numpy.save(f, numpy.zeros((144, 176), numpy.float32)) writes this 128-byte header
  // (format 1.0, the dictionary padded with spaces to a multiple of 64 and ended by '\n').
  const std::string bytes = EncodeNpy(std::vector<float>(144 * 176), 144, 176);
  std::string expected("\x93NUMPY\x01\x00\x76\x00", 10);
  expected += "{'descr': '<f4', 'fortran_order': False, 'shape': (144, 176), }";
  expected.append(128 - 1 - expected.size(), ' ');
  expected += '\n';
  ASSERT_EQ(bytes.size(), 128 + 144 * 176 * 4u);
  EXPECT_EQ(bytes.substr(0, 128), expected);
  EXPECT_EQ(EncodeNpy(std::vector<std::uint8_t>(6), 2, 3).substr(10, 16), "{'descr': '|u1',");
  EXPECT_EQ(EncodeNpy(std::vector<std::uint16_t>(6), 2, 3).size() % 2, 0u);
}

TEST(NpyFileTest, RoundTripKeepsEveryBit) {
  std::mt19937 rng(3);
  std::vector<float> f(11 * 7);
  for (float& v : f) {
    const std::uint32_t bits = rng();
    std::memcpy(&v, &bits, sizeof v);
  }
  f[0] = std::numeric_limits<float>::quiet_NaN();
  f[1] = -0.0f;
  std::vector<float> back;
  DecodeNpy(EncodeNpy(f, 11, 7), "f.npy", 11, 7, back);
  ASSERT_EQ(back.size(), f.size());
  EXPECT_EQ(std::memcmp(back.data(), f.data(), f.size() * sizeof(float)), 0);

  std::vector<std::uint16_t> u(5 * 3);
  for (auto& v : u) v = static_cast<std::uint16_t>(rng());
  std::vector<std::uint16_t> u_back;
  DecodeNpy(EncodeNpy(u, 5, 3), "u.npy", 5, 3, u_back);
  EXPECT_EQ(u_back, u);

  std::vector<std::uint8_t> b(4 * 4);
  for (auto& v : b) v = static_cast<std::uint8_t>(rng());
  std::vector<std::uint8_t> b_back;
  DecodeNpy(EncodeNpy(b, 4, 4), "b.npy", 4, 4, b_back);
  EXPECT_EQ(b_back, b);
}

TEST(NpyFileTest, RefusesWhatItCannotRead) {
  const std::string good = EncodeNpy(std::vector<float>(6, 1.0f), 2, 3);
  EXPECT_EQ(ErrorOf(good, 2, 3), "");
  EXPECT_NE(ErrorOf("P5\n", 2, 3).find("not a .npy file"), std::string::npos);
  EXPECT_NE(ErrorOf(good, 3, 2).find("shape (2, 3), expected (3, 2)"), std::string::npos);
  EXPECT_NE(ErrorOf(good.substr(0, good.size() - 1), 2, 3).find("bytes of data"), std::string::npos);
  EXPECT_NE(ErrorOf(EncodeNpy(std::vector<std::uint16_t>(6), 2, 3), 2, 3).find("holds '<u2'"), std::string::npos);
  std::string fortran = good;
  fortran.replace(fortran.find("False"), 5, "True ");
  EXPECT_NE(ErrorOf(fortran, 2, 3).find("Fortran"), std::string::npos);
  EXPECT_THROW(EncodeNpy(std::vector<float>(5), 2, 3), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
