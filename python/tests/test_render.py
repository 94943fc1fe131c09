# btfkit.render against `btf render`: the same pixels for one capture and for a sampling.
import numpy as np
import pytest

import btfkit
from conftest import btf_error, run_btf


def test_single_render_equals_btf_render(workdir):
    out = workdir / "single.exr"
    run_btf("render", "--surface", "vgroove:slope_deg=40,period=8", "--view", "30,10", "--light",
            "45,200", "--size", 32, "--spp", 2, "--seed", 9, "--pixel-format", "float", "-o", out)
    image = btfkit.render("vgroove:slope_deg=40,period=8", (30, 10), (45, 200), size=32, spp=2,
                          seed=9)
    assert image.shape == (32, 32, 3) and image.dtype == np.float32
    assert image.flags.c_contiguous and image.flags.owndata is False  # the C++ buffer, kept
    np.testing.assert_array_equal(image, btfkit.read_image(out))
    assert image.max() > 0
    # Another seed, other noise; no shadows, more light.
    assert not np.array_equal(image, btfkit.render("vgroove:slope_deg=40,period=8", (30, 10),
                                                   (45, 200), size=32, spp=2, seed=10))
    bright = btfkit.render("flat", (0, 0), (0, 0), size=16, spp=1, irradiance=2.0,
                           shadows=False)
    np.testing.assert_allclose(bright, 2 * btfkit.render("flat", (0, 0), (0, 0), size=16, spp=1),
                               rtol=1e-6)


def test_sampling_render_equals_btf_render_set(workdir, sampling_file):
    folder = workdir / "set"
    run_btf("render", "--surface", "coins:seed=7", "--sampling", sampling_file, "--size", 16,
            "--spp", 1, "--seed", 4, "--pixel-format", "float", "-o", folder, "-q")
    images, views, lights = btfkit.render("coins:seed=7", sampling=sampling_file, size=16, spp=1,
                                          seed=4)
    assert images.shape == (9, 5, 16, 16, 3)
    s = btfkit.sampling(sampling_file)
    np.testing.assert_array_equal(views, s.views)
    np.testing.assert_array_equal(lights, s.lights)
    for v in range(9):
        for l in range(5):
            np.testing.assert_array_equal(images[v, l],
                                          btfkit.read_image(folder / f"v{v:03d}_l{l:03d}.exr"))


def test_render_errors(workdir):
    with pytest.raises(ValueError, match=r"^view: \(95, 0\): theta 95 is outside \[0, 90\]"):
        btfkit.render("flat", (95, 0), (0, 0), size=8)
    with pytest.raises(ValueError, match=r"^light: expected \(theta, phi\) in degrees"):
        btfkit.render("flat", (0, 0), (1, 2, 3), size=8)
    with pytest.raises(ValueError, match=r"^light: missing"):
        btfkit.render("flat", (0, 0), size=8)
    with pytest.raises(ValueError, match=r"^render: give view and light"):
        btfkit.render("flat")
    with pytest.raises(ValueError, match="not both"):
        btfkit.render("flat", (0, 0), (0, 0), sampling="bonn-81")
    # The surface's own message, as btf render prints it.
    with pytest.raises(ValueError) as e:
        btfkit.render("vgroove:slope_deg=95", (0, 0), (0, 0), size=8)
    assert str(e.value) == btf_error("render", "--surface", "vgroove:slope_deg=95", "--view",
                                     "0,0", "--light", "0,0", "--size", 8, "-o",
                                     workdir / "x.exr")
    with pytest.raises(ValueError) as e:
        btfkit.render("flat", (0, 0), (0, 0), size=8, spp=0)
    assert str(e.value) == btf_error("render", "--surface", "flat", "--view", "0,0", "--light",
                                     "0,0", "--size", 8, "--spp", 0, "-o", workdir / "x.exr")
