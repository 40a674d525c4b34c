#!/usr/bin/env python3
"""The Python call overhead of demodulate and ik against the same C++ calls timed in C++ in
the same process (tofarm._tofarm._timing). Run by hand, not by `make test`:

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py

Each figure is the best of REPEATS repetitions (the machine's speed moves between runs), the
Python and C++ repetitions interleaved so that both see the same machine.
"""
import sys
import time

import tofarm
from tofarm import _tofarm

REPEATS = 7


def per_call_s(fn, calls):
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def best(rows):
    return {name: min(r[name] for r in rows) for name in rows[0]}


def main():
    timing = _tofarm._timing
    raw = tofarm.simulate(tofarm.Scene.default())["captures"]
    c = [raw.c0.copy(), raw.c1.copy(), raw.c2.copy(), raw.c3.copy()]
    frame = tofarm.demodulate(raw)
    arm = tofarm.ArmModel.al5d()
    target, pitch = (200.0, 50.0, 100.0), -30.0
    assert arm.ik(target, pitch)["reachable"]

    demod, ik = [], []
    for _ in range(REPEATS):
        demod.append({
            "C++ Demodulate (reused frame)": timing.demodulate_s(raw, 2000),
            "demodulate(raw, out=frame)": per_call_s(lambda: tofarm.demodulate(raw, out=frame), 2000),
            "demodulate(raw) (new frame)": per_call_s(lambda: tofarm.demodulate(raw), 2000),
            "demodulate(c0, c1, c2, c3, out=frame)":
                per_call_s(lambda: tofarm.demodulate(*c, out=frame), 2000),
        })
        ik.append({
            "C++ SolveIk": timing.solve_ik_s(arm, target, pitch, 200000),
            "ArmModel.ik (a dict)": per_call_s(lambda: arm.ik(target, pitch), 20000),
        })

    print(f"tofarm {tofarm.__version__}, Python {sys.version.split()[0]}, best of {REPEATS}")
    for title, rows, base in (("demodulate, one 176x144 frame", demod, "C++ Demodulate (reused frame)"),
                              ("ik, one reachable target", ik, "C++ SolveIk")):
        b = best(rows)
        print(f"\n{title}")
        for name, s in b.items():
            extra = "" if name == base else f"   overhead {(s - b[base]) * 1e6:8.3f} us ({s / b[base]:.2f}x)"
            print(f"  {name:40s} {s * 1e6:10.3f} us{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
