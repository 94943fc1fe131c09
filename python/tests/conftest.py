# Shared fixtures of the btfkit module's tests: the btf program of the same build, a small
# sampling, and datasets captured with `btf capture --no-rig` (real renders, real files).
import os
import pathlib
import shutil
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("BTF_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BTF = os.environ.get("BTF_EXE", str(SOURCE_DIR / "build" / "bin" / "btf"))

# 9 views x 5 lights: small enough to capture in a moment, rich enough to triangulate.
SAMPLING_YAML = """name: py-small
views:  [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 4}, {theta_deg: 60, count: 4, phi_offset_deg: 45}]
lights: [{theta_deg: 0, count: 1}, {theta_deg: 45, count: 4, phi_offset_deg: 20}]
"""


def run_btf(*args, check=True):
    """Runs the btf program; returns the CompletedProcess (text output)."""
    r = subprocess.run([BTF, *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"btf {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")
    return r


def btf_error(*args):
    """The one-line message of a btf command that must fail with bad input (exit 2)."""
    r = run_btf(*args, check=False)
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("btf: error: "), line
    return line[len("btf: error: "):]


@pytest.fixture(scope="session")
def workdir(tmp_path_factory):
    base = os.environ.get("BTF_TEST_TMP")
    d = (pathlib.Path(base) if base else tmp_path_factory.getbasetemp()) / f"btfkit-{os.getpid()}"
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def sampling_file(workdir):
    p = workdir / "sampling.yaml"
    p.write_text(SAMPLING_YAML)
    return p


def capture(out, sampling, size=32, spp=1, surface="coins:seed=7", pixel_format="float", seed=3):
    run_btf("capture", "--no-rig", "-q", "--sampling", sampling, "--size", size, "--spp", spp,
            "--surface", surface, "--pixel-format", pixel_format, "--seed", seed, "--out", out)
    return out


@pytest.fixture(scope="session")
def dataset_dir(workdir, sampling_file):
    """A 32x32 RGB float-EXR dataset of the small sampling (coins, seed 3)."""
    return capture(workdir / "dataset", sampling_file)


def with_missing(src, dst, pairs, status="missing"):
    """A copy of dataset `src` in which the (view, light) pairs were not captured."""
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst)
    lines = (dst / "dataset.yaml").read_text().splitlines(keepends=True)
    for i, line in enumerate(lines):
        for v, l in pairs:
            head = f"  - {{view: {v}, light: {l}, status: captured,"
            if line.startswith(head):
                body = line.rstrip("\n}").replace("status: captured", f"status: {status}")
                lines[i] = body + ', reason: "left out by the test"}\n'
    (dst / "dataset.yaml").write_text("".join(lines))
    return dst
