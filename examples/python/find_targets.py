#!/usr/bin/env python3
"""Finds the retro-reflective targets in a real SR4000 frame and prints them; draws the
amplitude image with the targets when matplotlib is installed.

    PYTHONPATH=build/python python3 examples/python/find_targets.py [FRAME.dat] [--save PNG]

FRAME.dat defaults to ../shared/data/sr4000/Y1/frm_0001.dat (seen from the project's root).
Without --save the figure is shown in a window (when there is a display).
"""
import argparse
import os
import pathlib
import sys

import numpy as np

import tofarm

PROJECT_DIR = pathlib.Path(__file__).resolve().parents[2]


def default_frame():
    shared = os.environ.get("TOFARM_SHARED_DIR", str(PROJECT_DIR.parent / "shared"))
    return pathlib.Path(shared) / "data" / "sr4000" / "Y1" / "frm_0001.dat"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("frame", nargs="?", type=pathlib.Path, default=default_frame())
    parser.add_argument("--save", type=pathlib.Path, help="write the figure to this PNG")
    args = parser.parse_args()

    frame = tofarm.read_sr4000(args.frame)
    found = tofarm.find_targets(frame)
    print(f"{args.frame}: {frame.width}x{frame.height} px, {int(frame.valid.sum())} valid, "
          f"{len(found['targets'])} target(s) of {found['components']} component(s), "
          f"amplitude threshold {found['threshold']:.1f}")
    print("identified" if found["identified"] else f"not identified: {found['reason']}")
    print(f"{'name':8} {'u_px':>8} {'v_px':>8} {'x_mm':>9} {'y_mm':>9} {'z_mm':>9} {'pixels':>6}")
    for t in found["targets"]:
        x, y, z = t["p_C_mm"]
        print(f"{t['name'] or '-':8} {t['pixel'][0]:8.2f} {t['pixel'][1]:8.2f} "
              f"{x:9.2f} {y:9.2f} {z:9.2f} {t['pixels']:6d}")

    try:
        import matplotlib
        if args.save:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure", file=sys.stderr)
        return 0
    fig, ax = plt.subplots(figsize=(7, 6))
    image = ax.imshow(frame.amplitude, cmap="gray",
                      vmax=np.nanpercentile(frame.amplitude, 99.5))
    fig.colorbar(image, ax=ax, label="amplitude")
    for t in found["targets"]:
        u, v = t["pixel"]
        ax.plot(u, v, "r+", markersize=14)
        ax.annotate(t["name"] or "?", (u, v), xytext=(5, -5), textcoords="offset points",
                    color="red")
    ax.set_title(f"{args.frame.name}: {len(found['targets'])} target(s)")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    if args.save:
        fig.savefig(args.save, dpi=100)
        print(f"wrote {args.save}")
    else:
        plt.show()
    return 0


if __name__ == "__main__":
    sys.exit(main())
