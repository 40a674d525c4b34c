// tofarm background: the range background of the simulated cell with the arm at rest, or of
// a live camera's view (docs/objects.md), written in the format of docs/formats.md.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "apps/tofarm/commands.h"
#include "apps/tofarm/rig.h"
#include "tofarm/common/json.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/studies/pick_study.h"

namespace tofarm::apps {
namespace {

struct BackgroundFlags {
  RigFlags rig;
  int frames = 50;
  std::string out;
  bool json = false;
};

void Run(const BackgroundFlags& flags) {
  int left_out = 0;
  const std::unique_ptr<Rig> rig = Rig::OpenCamera(flags.rig, "background", [&] {
    sim::Scene scene = flags.rig.scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(flags.rig.scene_file);
    // The background is taken before new objects enter: the scene's dynamic objects are left out.
    std::erase_if(scene.objects, [&](const sim::SceneObject& o) { return o.dynamic && ++left_out; });
    // Taken at another time than the scene's frames: its noise is not theirs.
    scene.seed = studies::BackgroundSeed(scene.seed);
    return scene;
  });
  const tof::Frame f = rig->camera()->CaptureAveraged(flags.frames);
  rig->Finish();
  const objects::BackgroundModel model = objects::BackgroundFromFrame(f, flags.frames);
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
                     .Set("camera", rig->description())
                     .Dump(2)
              << "\n";
    return;
  }
  std::printf("background (%s): %d frames averaged, %d of %d pixels valid", rig->description().c_str(), flags.frames,
              valid, model.pixel_count());
  if (rig->simulation()) std::printf(", arm at rest, %d dynamic object(s) left out", left_out);
  std::printf(" -> %s\n", flags.out.c_str());
}

}  // namespace

void AddBackgroundCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<BackgroundFlags>();
  CLI::App* sub = app.add_subcommand(
      "background",
      "Take the range background of the simulated cell (arm at its rest pose, the scene's dynamic "
      "objects left out: they enter afterwards), or of what a live SR4000 sees (--camera sr4000:...), "
      "and write it (docs/objects.md, docs/formats.md).");
  sub->add_option("--scene", flags->rig.scene_file, "Scene YAML file; default: the embedded default scene");
  AddCameraOptions(sub, flags->rig.camera, flags->rig.sr4000);
  AddRecordOption(sub, flags->rig.record);
  sub->add_option("--frames", flags->frames, "Frames averaged")->capture_default_str()->check(CLI::Range(2, 10000));
  sub->add_option("--out", flags->out, "Background file to write")->required();
  sub->add_flag("--json", flags->json, "Print the result as JSON");
  sub->callback([flags, &exit_code] {
    Run(*flags);
    exit_code = kExitOk;
  });
}

}  // namespace tofarm::apps
