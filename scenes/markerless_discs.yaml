# scenes/markerless.yaml's cell and arm shape with the target discs on (arm.discs: true): both
# calibrations run on it, `tofarm calibrate` (the discs; it lowers the integration time until no
# disc pixel saturates) and `tofarm calibrate --markerless` (the shape; the 15 ms integration
# saturates the discs, whose pixels it leaves out), and `tofarm report --compare` compares them
# (docs/calibration.md, "Markerless calibration").
camera:
  integration_time_ms: 15
arm:
  discs: true
  shape: al5d
