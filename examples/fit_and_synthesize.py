#!/usr/bin/env python3
"""Loads a btfkit dataset, fits a TensorTexture, synthesizes a view and a light that were
not sampled, and saves the image as an sRGB PNG.

    btf capture --no-rig --sampling tensortextures-777 --size 64 --spp 1 --out coins64
    PYTHONPATH=build/python /usr/bin/python3 examples/fit_and_synthesize.py coins64 novel.png
"""
import sys

import numpy as np

import btfkit


def main(dataset, out):
    ds = btfkit.Dataset(dataset)  # reads dataset.yaml; the images load on first use
    print(ds)
    model = btfkit.fit(ds, ranks=(12, 8))  # or energy=0.99: ranks keeping 99 % of each mode
    print(f"{model}: PSNR {model.stats.psnr_db:.1f} dB on the captured images, "
          f"{ds.data.size / model.stored_values:.0f}x smaller")

    # Between the sampled rings: views at 30 and 45 degrees, lights at 25 and 50.
    view, light = (40.0, 10.0), (35.0, 200.0)
    image = model.synthesize(view, light)  # (H, W, 3) float32, linear
    nearest = np.argmin(np.abs(ds.views - view).sum(axis=1))
    print(f"synthesized view {view}, light {light} (nearest sampled view {ds.views[nearest]})")
    btfkit.write_image(out, image, exposure=np.pi)  # pi: a white plane lit head-on is white
    print(f"wrote {out}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(f"usage: {sys.argv[0]} DATASET OUT.png")
    main(sys.argv[1], sys.argv[2])
