#include "tofarm/tof/raw_captures_file.h"

#include <stdexcept>
#include <string>

#include "tofarm/common/file_io.h"
#include "tofarm/tof/png_image.h"

namespace tofarm::tof {

RawCaptures ReadRawCaptures(const std::array<std::filesystem::path, 4>& paths) {
  RawCaptures raw;
  for (int k = 0; k < 4; ++k) {
    const std::string name = paths[k].string();
    std::error_code ec;
    if (!std::filesystem::exists(paths[k], ec)) throw std::runtime_error(name + ": no such file");
    Gray16Image img = DecodeGray16Png(common::ReadFile(paths[k]), name);
    if (k == 0) {
      raw.width = img.width;
      raw.height = img.height;
    } else if (img.width != raw.width || img.height != raw.height) {
      throw std::runtime_error(name + ": is " + std::to_string(img.width) + "x" +
                               std::to_string(img.height) + " but " + paths[0].string() + " is " +
                               std::to_string(raw.width) + "x" + std::to_string(raw.height) +
                               "; the four captures must match");
    }
    raw.c[k] = std::move(img.pixels);
  }
  return raw;
}

std::vector<common::NamedFile> EncodeRawCaptures(const RawCaptures& captures) {
  std::vector<common::NamedFile> png;
  for (int k = 0; k < 4; ++k) {
    Gray16Image img;
    img.width = captures.width;
    img.height = captures.height;
    img.pixels = captures.c[k];
    png.emplace_back("c" + std::to_string(k) + ".png",
                     EncodeGray16Png(img, {{"tofarm:capture", "C" + std::to_string(k)}}));
  }
  return png;
}

void WriteRawCaptures(const RawCaptures& captures, const std::filesystem::path& dir) {
  common::WriteFileSet(dir, EncodeRawCaptures(captures));
}

}  // namespace tofarm::tof
