# The README's Python example and examples/fit_and_synthesize.py run as written, on a
# dataset made by the README's own capture command.
import os
import pathlib
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import btfkit
from conftest import SOURCE_DIR, run_btf

README = (SOURCE_DIR / "README.md").read_text()
EXAMPLE = SOURCE_DIR / "examples" / "fit_and_synthesize.py"
CAPTURE = "btf capture --no-rig --sampling tensortextures-777 --size 64 --spp 1 --out coins64"
RUN = "PYTHONPATH=build/python /usr/bin/python3 examples/fit_and_synthesize.py coins64 novel.png"


@pytest.fixture(scope="module")
def here(workdir):
    """A folder holding the README's coins64 dataset."""
    d = workdir / "readme"
    d.mkdir()
    assert CAPTURE in README and CAPTURE in EXAMPLE.read_text()
    run_btf(*CAPTURE.split()[1:-1], d / "coins64", "-q")
    return d


def readme_python_block():
    """The README's indented code block that starts with `import btfkit`."""
    m = re.search(r"\n((?:    import btfkit\n)(?:    .*\n)+)", README)
    assert m, "no Python example in README.md"
    return textwrap.dedent(m.group(1))


@pytest.fixture(scope="module")
def script_output(here):
    """Runs the example script as the README does; returns its stdout."""
    r = subprocess.run([sys.executable, str(EXAMPLE), "coins64", "novel.png"], cwd=here,
                       env=dict(os.environ), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_example_script(here, script_output):
    assert RUN in README
    assert "wrote novel.png" in script_output
    png = btfkit.read_image(here / "novel.png")
    assert png.shape == (64, 64, 3)
    assert 0.05 < png.mean() < 0.95  # an image, not black or white


def test_readme_block(here, script_output):
    code = readme_python_block()
    assert "btfkit.fit" in code and "synthesize" in code
    block = here / "block"
    block.mkdir()
    (block / "coins64").symlink_to(here / "coins64")
    cwd = os.getcwd()
    os.chdir(block)
    try:
        scope = {}
        exec(compile(code, "README.md", "exec"), scope)
    finally:
        os.chdir(cwd)
    assert scope["ds"].data.shape == (37, 21, 64, 64, 3)
    assert scope["image"].shape == (64, 64, 3)
    # The same picture as the example script's (exposure 3.14 there, pi here).
    ours = btfkit.read_image(block / "novel.png")
    script = btfkit.read_image(here / "novel.png")
    assert np.abs(ours - script).max() <= 1.5 / 255
