// tofarm background: the range background of the simulated cell with the arm at rest
// (docs/objects.md), written in the format of docs/formats.md.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "apps/tofarm/commands.h"
#include "tofarm/common/json.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/studies/pick_study.h"

namespace tofarm::apps {
namespace {

struct BackgroundFlags {
  std::string scene_file;
  int frames = 50;
  std::string out;
  bool json = false;
};

void Run(const BackgroundFlags& flags) {
  sim::Scene scene = flags.scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(flags.scene_file);
  // The background is taken before new objects enter: the scene's dynamic objects are left out.
  int left_out = 0;
  for (const sim::SceneObject& o : scene.objects) left_out += o.dynamic ? 1 : 0;
  const objects::BackgroundModel model = studies::SceneBackground(scene, flags.frames);
  objects::SaveBackground(model, flags.out);
  int valid = 0;
  for (int i = 0; i < model.pixel_count(); ++i) valid += model.valid(i) ? 1 : 0;
  if (flags.json) {
    std::cout << common::Json::MakeObject()
                     .Set("out", flags.out)
                     .Set("frames", flags.frames)
                     .Set("width", model.width)
                     .Set("height", model.height)
                     .Set("valid_pixels", valid)
                     .Set("dynamic_objects_left_out", left_out)
                     .Dump(2)
              << "\n";
    return;
  }
  std::printf("background: %d frames averaged, %d of %d pixels valid, arm at rest, %d dynamic object(s) left out -> %s\n",
              flags.frames, valid, model.pixel_count(), left_out, flags.out.c_str());
}

}  // namespace

void AddBackgroundCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<BackgroundFlags>();
  CLI::App* sub = app.add_subcommand(
      "background",
      "Take the range background of the simulated cell (arm at its rest pose, the scene's dynamic "
      "objects left out: they enter afterwards) and write it (docs/objects.md, docs/formats.md).");
  sub->add_option("--scene", flags->scene_file, "Scene YAML file; default: the embedded default scene");
  sub->add_option("--frames", flags->frames, "Frames averaged")->capture_default_str()->check(CLI::Range(2, 10000));
  sub->add_option("--out", flags->out, "Background file to write")->required();
  sub->add_flag("--json", flags->json, "Print the result as JSON");
  sub->callback([flags, &exit_code] {
    Run(*flags);
    exit_code = kExitOk;
  });
}

}  // namespace tofarm::apps
