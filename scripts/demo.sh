#!/usr/bin/env bash
# The main job: the embedded default scene (the paper's set-up) end to end. Simulate a
# frame, find and name the targets, calibrate the arm with nothing but the camera, then
# check the calibration against the simulator's truth, and send the tool to a camera-frame
# point through the calibration. Outputs go to out/demo/.
set -euo pipefail
bin=${1:-build/bin/tofarm}
out=${TOFARM_DEMO_OUT:-out/demo}
mkdir -p "$out"

echo "== 1/5  tofarm simulate: one frame of the default scene -> $out/frame/"
"$bin" simulate --out "$out/frame"
echo
echo "== 2/5  tofarm targets --scene: the retro-reflective targets, named, against the truth"
"$bin" targets --scene
echo
echo "== 3/5  tofarm calibrate: base rotations, servo sweeps, joint refinement, validation"
"$bin" calibrate --out "$out/calibration.yaml"
echo
echo "== 4/5  tofarm evaluate: the calibration against the simulator's truth"
"$bin" evaluate --calibration "$out/calibration.yaml"
echo
echo
echo "== 5/5  tofarm goto: the tool centre point to a point in camera coordinates, closed loop"
"$bin" goto --calibration "$out/calibration.yaml" --target-mm -180 -20 880
echo
echo "Calibration written to $out/calibration.yaml (format: docs/calibration.md)."
