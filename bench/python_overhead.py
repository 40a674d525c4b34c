#!/usr/bin/env python3
"""The Python call overhead of demodulate and ik against the same C++ calls timed in C++ in
the same process (tofarm._tofarm._timing). Run by hand, not by `make test`:

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py

The machine's speed drifts within seconds, so the Python and C++ loops alternate in short
rounds; each figure is the best round, and the overhead is the median over the rounds of the
difference between a Python round and the C++ round just before it.
"""
import statistics
import sys
import time

import tofarm
from tofarm import _tofarm

ROUNDS = 41


def per_call_s(fn, calls):
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def report(title, cpp_name, cpp, python):
    print(f"\n{title}: best of {ROUNDS} rounds; overhead = median of (Python − C++) per round")
    print(f"  {cpp_name:40s} {min(cpp) * 1e6:9.3f} us")
    for name, times in python.items():
        overhead = statistics.median(p - c for p, c in zip(times, cpp))
        print(f"  {name:40s} {min(times) * 1e6:9.3f} us   overhead {overhead * 1e6:7.3f} us"
              f" ({min(times) / min(cpp):.2f}x the best C++ round)")


def main():
    timing = _tofarm._timing
    raw = tofarm.simulate(tofarm.Scene.default())["captures"]
    c = [raw.c0.copy(), raw.c1.copy(), raw.c2.copy(), raw.c3.copy()]
    frame = tofarm.demodulate(raw)
    arm = tofarm.ArmModel.al5d()
    target, pitch = (200.0, 50.0, 100.0), -30.0
    assert arm.ik(target, pitch)["reachable"]

    python_demod = {
        "demodulate(raw, out=frame)": lambda: tofarm.demodulate(raw, out=frame),
        "demodulate(raw)  (a new frame)": lambda: tofarm.demodulate(raw),
        "demodulate(c0, c1, c2, c3, out=frame)": lambda: tofarm.demodulate(*c, out=frame),
    }
    cpp_demod, py_demod = [], {k: [] for k in python_demod}
    cpp_ik, py_ik = [], []
    for _ in range(ROUNDS):
        cpp_demod.append(timing.demodulate_s(raw, 200))
        for name, fn in python_demod.items():
            py_demod[name].append(per_call_s(fn, 200))
        cpp_ik.append(timing.solve_ik_s(arm, target, pitch, 20000))
        py_ik.append(per_call_s(lambda: arm.ik(target, pitch), 2000))

    print(f"tofarm {tofarm.__version__}, Python {sys.version.split()[0]}")
    report("demodulate, one 176x144 SR4000 frame", "C++ tof::Demodulate (reused frame)",
           cpp_demod, py_demod)
    report("ik, one reachable target", "C++ arm::SolveIk", cpp_ik, {"ArmModel.ik (a dict)": py_ik})
    return 0


if __name__ == "__main__":
    sys.exit(main())
