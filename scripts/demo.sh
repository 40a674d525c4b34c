#!/usr/bin/env bash
# The main job: the embedded default scene (the paper's set-up) end to end. Simulate a
# frame, find and name the targets, calibrate the arm with nothing but the camera, then
# check the calibration against the simulator's truth. Outputs go to out/demo/.
set -euo pipefail
bin=${1:-build/bin/tofarm}
out=${TOFARM_DEMO_OUT:-out/demo}
mkdir -p "$out"

echo "== 1/4  tofarm simulate: one frame of the default scene -> $out/frame/"
"$bin" simulate --out "$out/frame"
echo
echo "== 2/4  tofarm targets --scene: the retro-reflective targets, named, against the truth"
"$bin" targets --scene
echo
echo "== 3/4  tofarm calibrate: base rotations, servo sweeps, joint refinement, validation"
"$bin" calibrate --out "$out/calibration.yaml"
echo
echo "== 4/4  tofarm evaluate: the calibration against the simulator's truth"
"$bin" evaluate --calibration "$out/calibration.yaml"
echo
echo "Calibration written to $out/calibration.yaml (format: docs/calibration.md)."
