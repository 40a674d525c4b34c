format: tofarm-calibration/1
tofarm_version: 0.1.0
created: 2026-12-16T07:00:00Z
source: simulated
