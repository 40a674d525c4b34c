"""tofarm: calibrate and control a robot arm without position feedback with a time-of-flight
camera. The C++ library's core, with NumPy arrays in and out (docs/python.md).

Frames and units follow docs/notation.md: frame C is the camera (x right, y down, z forward),
B the arm base; arrays of a frame are in metres, results named ``*_mm`` in millimetres,
``*_deg`` in degrees and ``*_us`` in microseconds, as in the command line's JSON.
"""
from ._tofarm import (  # noqa: F401
    __version__,
    ArmModel,
    Calibration,
    CameraModel,
    Frame,
    RawCaptures,
    Scene,
    average_frames,
    calibrate,
    demodulate,
    find_targets,
    goto,
    pick,
    read_raw_captures,
    read_sr4000,
    simulate,
)
