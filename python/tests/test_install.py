"""`cmake --install` puts an importable package (and the program) under the prefix."""
import os
import shutil
import subprocess
import sys

import pytest


def test_cmake_install_gives_an_importable_package(tmp_path):
    build = os.environ.get("TOFARM_BUILD_DIR")
    cmake = shutil.which("cmake")
    if not build or not cmake:
        pytest.skip("TOFARM_BUILD_DIR (the build folder) or cmake is missing")
    p = subprocess.run([cmake, "--install", build, "--prefix", tmp_path], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    site = tmp_path / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / \
        "dist-packages"
    code = "import tofarm; print(tofarm.__file__); print(tofarm.__version__)"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       env=dict(os.environ, PYTHONPATH=str(site)))
    assert p.returncode == 0, p.stderr
    path, version = p.stdout.split()
    assert path == str(site / "tofarm" / "__init__.py")
    program = subprocess.run([tmp_path / "bin" / "tofarm", "--version"], capture_output=True,
                             text=True)
    assert program.stdout.strip() == f"tofarm {version}"
