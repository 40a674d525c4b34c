// Fuzz target: an arm YAML document (tofarm::arm::ReadArmModel, every key checked).
#include <string>

#include "fuzz/fuzz_target.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/common/yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto root = tofarm::common::YamlNode::LoadString(
        std::string(tofarm::fuzz::AsText(data, size)), "fuzz arm");
    tofarm::arm::ReadArmModel(root);
    root.CheckAllKeysUsed();
  });
  return 0;
}
