# btfkit.read_image and btfkit.write_image: EXR round trips, sRGB PNG previews, errors.
import numpy as np
import pytest

import btfkit


def test_exr_round_trip_and_png_preview(workdir):
    rng = np.random.default_rng(1)
    image = rng.random((5, 7, 3), dtype=np.float32)
    btfkit.write_image(workdir / "a.exr", image, pixel_format="float")
    np.testing.assert_array_equal(btfkit.read_image(workdir / "a.exr"), image)
    btfkit.write_image(workdir / "h.exr", image)  # half floats by default
    np.testing.assert_array_equal(btfkit.read_image(workdir / "h.exr"),
                                  image.astype(np.float16).astype(np.float32))
    grey = rng.random((4, 6))
    btfkit.write_image(workdir / "g.exr", grey, pixel_format="float")
    np.testing.assert_allclose(btfkit.read_image(workdir / "g.exr")[..., 0], grey, rtol=1e-7)

    # PNG: 8-bit sRGB of exposure * value, clipped.
    ramp = np.linspace(0, 1, 11, dtype=np.float32).reshape(1, 11, 1).repeat(3, axis=2)
    btfkit.write_image(workdir / "p.png", ramp, exposure=2.0)
    png = btfkit.read_image(workdir / "p.png")
    assert png.shape == (1, 11, 3)
    lin = np.clip(2.0 * ramp, 0, 1)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    np.testing.assert_allclose(png, np.round(srgb * 255) / 255, atol=1.01 / 255)


def test_image_errors(workdir):
    with pytest.raises(FileNotFoundError, match="cannot read image: no such file"):
        btfkit.read_image(workdir / "absent.exr")
    (workdir / "junk.exr").write_bytes(b"not an image")
    with pytest.raises(ValueError, match="junk.exr: cannot read image"):
        btfkit.read_image(workdir / "junk.exr")
    with pytest.raises(FileNotFoundError, match="folder .* does not exist"):
        btfkit.write_image(workdir / "no" / "dir.exr", np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match=r"^image: expected an \(H, W, C\) or \(H, W\) float"):
        btfkit.write_image(workdir / "x.exr", np.zeros(3))
    with pytest.raises(ValueError, match="^pixel_format: 'double' is not half or float"):
        btfkit.write_image(workdir / "x.exr", np.zeros((2, 2)), pixel_format="double")
