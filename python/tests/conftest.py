"""Shared fixtures: the built command-line program (for round trips against the C++ results)
and the real SR4000 frames in ../shared/data/sr4000 (tests using them skip when absent)."""
import json
import os
import pathlib
import subprocess

import pytest

PROJECT_DIR = pathlib.Path(__file__).resolve().parents[2]


def shared_sr4000_dir():
    shared = os.environ.get("TOFARM_SHARED_DIR", str(PROJECT_DIR.parent / "shared"))
    return pathlib.Path(shared) / "data" / "sr4000"


class Cli:
    """Runs `tofarm ARGS...`: returns (exit code, stdout, stderr)."""

    def __init__(self, binary):
        self.binary = binary

    def run(self, *args):
        p = subprocess.run([self.binary, *map(str, args)], capture_output=True, text=True,
                           timeout=120)
        return p.returncode, p.stdout, p.stderr

    def json(self, *args, ok=(0,)):
        code, out, err = self.run(*args, "--json")
        assert code in ok, f"tofarm {' '.join(map(str, args))}: exit {code}: {err}"
        return json.loads(out)

    def error(self, *args):
        """The one-line error message of a failing command, without the 'tofarm: error: '."""
        code, _, err = self.run(*args)
        assert code == 1, f"expected exit 1, got {code}: {err}"
        prefix = "tofarm: error: "
        assert err.startswith(prefix), err
        return err[len(prefix):].strip()


@pytest.fixture(scope="session")
def cli():
    binary = os.environ.get("TOFARM_BINARY")
    if not binary or not os.path.exists(binary):
        pytest.skip("TOFARM_BINARY (the built tofarm program) is not set")
    return Cli(binary)


@pytest.fixture(scope="session")
def sr4000_frames():
    d = shared_sr4000_dir()
    frames = sorted(d.glob("Y*/frm_*.dat"))
    if not frames:
        pytest.skip(f"{d} not found (the real SR4000 frames)")
    return frames


@pytest.fixture(scope="session")
def cli_calibration(cli, tmp_path_factory):
    """`tofarm calibrate --json` on the default scene: (calibration file path, JSON report)."""
    path = tmp_path_factory.mktemp("calibration") / "calibration.yaml"
    report = cli.json("calibrate", "--out", path)
    assert report["accepted"], report["refusals"]
    return path, report
