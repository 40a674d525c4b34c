"""examples/python/find_targets.py runs on a real SR4000 frame and prints what
find_targets finds (its figure written when matplotlib is installed)."""
import importlib.util
import os
import subprocess
import sys

import tofarm
from conftest import PROJECT_DIR

EXAMPLE = PROJECT_DIR / "examples" / "python" / "find_targets.py"


def test_find_targets_example(sr4000_frames, tmp_path):
    frame = sr4000_frames[0]
    png = tmp_path / "targets.png"
    p = subprocess.run([sys.executable, EXAMPLE, frame, "--save", png], capture_output=True,
                       text=True, timeout=120, env=dict(os.environ, MPLBACKEND="Agg"))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    found = tofarm.find_targets(tofarm.read_sr4000(frame))
    assert lines[0].startswith(f"{frame}: 176x144 px")
    assert f"{len(found['targets'])} target(s)" in lines[0]
    assert lines[2].split() == ["name", "u_px", "v_px", "x_mm", "y_mm", "z_mm", "pixels"]
    assert len(lines) >= 3 + len(found["targets"])
    if importlib.util.find_spec("matplotlib"):
        assert png.stat().st_size > 1000
    else:
        assert not png.exists()


def test_find_targets_example_reads_the_default_frame(sr4000_frames, tmp_path):
    # No path: ../shared/data/sr4000/Y1/frm_0001.dat (or TOFARM_SHARED_DIR's).
    p = subprocess.run([sys.executable, EXAMPLE, "--save", tmp_path / "t.png"],
                       capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert p.returncode == 0, p.stderr
    assert "frm_0001.dat: 176x144 px" in p.stdout.splitlines()[0]
