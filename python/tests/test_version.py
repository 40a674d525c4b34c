import re

import tofarm
from conftest import PROJECT_DIR


def project_version():
    text = (PROJECT_DIR / "CMakeLists.txt").read_text()
    return re.search(r"project\(tofarm VERSION ([0-9.]+)", text).group(1)


def test_module_version_is_the_cmake_project_version():
    assert tofarm.__version__ == project_version()


def test_cli_version_is_the_same(cli):
    code, out, _ = cli.run("--version")
    assert code == 0
    assert out.strip() == f"tofarm {tofarm.__version__}"
