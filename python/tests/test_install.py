# `cmake --install` puts the module and its type stub into the prefix's site-packages, and
# /usr/bin/python3 imports the installed module from there.
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

BUILD = os.environ.get("BTF_BINARY_DIR")
SITE = os.environ.get("BTF_PYTHON_INSTALL_DIR")


@pytest.mark.skipif(not BUILD or not SITE, reason="run by ctest (needs the build folder)")
def test_installed_module_imports(workdir):
    prefix = workdir / "prefix"
    shutil.rmtree(prefix, ignore_errors=True)
    subprocess.run(["cmake", "--install", BUILD, "--prefix", str(prefix)], check=True,
                   capture_output=True)
    site = prefix / SITE
    assert (site / "btfkit.pyi").is_file()
    assert list(site.glob("btfkit.cpython-*.so"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    r = subprocess.run([sys.executable, "-c", "import btfkit; print(btfkit.__file__); "
                        "print(btfkit.sampling('bonn-81').views.shape)"],
                       env=env, cwd=workdir, capture_output=True, text=True, check=True)
    where, shape = r.stdout.split("\n")[:2]
    assert pathlib.Path(where).parent == site
    assert shape == "(81, 2)"
