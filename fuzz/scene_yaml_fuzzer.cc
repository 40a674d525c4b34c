// Fuzz target: a scene YAML document (tofarm::sim::ReadScene through YamlNode::LoadString).
#include <string>

#include "fuzz/fuzz_target.h"
#include "tofarm/common/yaml.h"
#include "tofarm/sim/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto root = tofarm::common::YamlNode::LoadString(
        std::string(tofarm::fuzz::AsText(data, size)), "fuzz scene");
    tofarm::sim::ReadScene(root);
  });
  return 0;
}
