# btfkit.Dataset on folders `btf capture` wrote: the manifest's tables, the images as a
# numpy view without copies, iteration, and errors.
import gc
import resource

import numpy as np
import pytest

import btfkit
from conftest import btf_error, capture, run_btf, with_missing


def test_manifest_tables(dataset_dir, sampling_file):
    ds = btfkit.Dataset(dataset_dir)
    assert not ds.loaded
    assert ds.shape == (9, 5, 32, 32, 3)
    assert ds.name == "py-small" and ds.seed == 3 and "coins" in ds.camera
    s = btfkit.sampling(sampling_file)
    np.testing.assert_allclose(ds.views, s.views)
    np.testing.assert_allclose(ds.lights, s.lights)
    assert ds.status.shape == (9, 5) and (ds.status == "captured").all()
    assert ds.captured.dtype == bool and ds.captured.all()
    # --no-rig: the directions reached are the ones requested.
    achieved = ds.achieved
    assert achieved.shape == (9, 5, 4)
    np.testing.assert_allclose(achieved[..., :2], np.broadcast_to(s.views[:, None], (9, 5, 2)),
                               atol=1e-9)
    np.testing.assert_allclose(achieved[..., 2:], np.broadcast_to(s.lights[None], (9, 5, 2)),
                               atol=1e-9)
    assert not ds.loaded  # none of that read an image


def test_data_is_the_images_without_a_copy(dataset_dir, workdir):
    ds = btfkit.Dataset(dataset_dir)
    data = ds.data
    assert ds.loaded
    assert data.shape == (9, 5, 32, 32, 3) and data.dtype == np.float32
    # A view of the C++ tensor: its base is the dataset, every access is the same memory,
    # and it cannot be written.
    assert data.base is ds
    assert not data.flags.owndata and not data.flags.writeable
    address = data.__array_interface__["data"][0]
    assert ds.data.__array_interface__["data"][0] == address
    assert np.shares_memory(ds.data, data)
    with pytest.raises(ValueError):
        data[0, 0, 0, 0, 0] = 1
    # Each sample is the EXR btf capture wrote, bit for bit.
    for v in range(9):
        for l in range(5):
            np.testing.assert_array_equal(data[v, l],
                                          btfkit.read_image(dataset_dir / f"images/v{v:03d}_l{l:03d}.exr"))
    # ... and what `btf dataset export` writes for numpy.
    run_btf("dataset", "export", "-q", dataset_dir, "-o", workdir / "export")
    np.testing.assert_array_equal(data, np.load(workdir / "export" / "data.npy"))
    np.testing.assert_array_equal(ds.achieved, np.load(workdir / "export" / "achieved_directions.npy"))

    # The view keeps the dataset alive; the memory stays put (no copy per access).
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    views = [ds.data for _ in range(50)]
    assert all(np.shares_memory(x, data) for x in views)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss < 50 * data.nbytes / 1024 / 4
    del ds, views
    gc.collect()
    np.testing.assert_array_equal(data[3, 2], btfkit.read_image(dataset_dir / "images/v003_l002.exr"))


def test_iteration_and_samples(dataset_dir):
    ds = btfkit.Dataset(dataset_dir)
    samples = list(ds)
    assert len(ds) == len(samples) == 45
    assert [(s.view, s.light) for s in samples] == [(v, l) for v in range(9) for l in range(5)]
    s = ds[6, 3]
    assert s.status == "captured" and s.file == "images/v006_l003.exr" and s.reason == ""
    np.testing.assert_allclose(s.view_direction, ds.views[6])
    np.testing.assert_allclose(s.light_achieved, ds.lights[3])
    assert np.shares_memory(s.image, ds.data)
    np.testing.assert_array_equal(s.image, ds.data[6, 3])
    with pytest.raises(IndexError, match=r"no sample \(view 9, light 0\)"):
        ds[9, 0]


def test_missing_samples(dataset_dir, workdir):
    ds = btfkit.Dataset(with_missing(dataset_dir, workdir / "holes", [(2, 1), (7, 4)]))
    assert ds.status[2, 1] == "missing" and ds.status[7, 4] == "missing"
    assert ds.captured.sum() == 43
    assert ds[2, 1].image is None and ds[2, 1].reason == "left out by the test"
    np.testing.assert_array_equal(ds.data[2, 1], 0)  # not captured: zeros
    assert ds.data[2, 2].max() > 0


def test_dataset_errors(dataset_dir, workdir):
    with pytest.raises(FileNotFoundError) as e:
        btfkit.Dataset(workdir / "nowhere")
    assert str(e.value) == btf_error("fit", workdir / "nowhere", "-o", workdir / "m.ttex")
    assert str(e.value) == f"{workdir / 'nowhere'}: no such dataset folder"

    bad = with_missing(dataset_dir, workdir / "bad", [])
    text = (bad / "dataset.yaml").read_text().replace("seed: 3", "seed: three")
    (bad / "dataset.yaml").write_text(text)
    with pytest.raises(ValueError) as e:
        btfkit.Dataset(bad)
    assert str(e.value) == btf_error("fit", bad, "-o", workdir / "m.ttex")
    assert "dataset.yaml:4" in str(e.value)

    # A damaged image is found when the images are loaded.
    broken = with_missing(dataset_dir, workdir / "broken", [])
    (broken / "images/v001_l001.exr").write_bytes(b"\0" * 100)
    ds = btfkit.Dataset(broken)
    with pytest.raises(ValueError) as e:
        ds.load()
    # (btf fit checks the checksums first; past that check it meets the same damaged file)
    assert str(e.value) == btf_error("fit", broken, "--no-verify", "-o", workdir / "m.ttex")
    assert not ds.loaded


def test_bigger_dataset_loads_in_parallel(workdir, sampling_file):
    # Row blocks of an odd width (not a multiple of the 16-float vectors).
    big = capture(workdir / "wide", sampling_file, size=37)
    ds = btfkit.Dataset(big).load()
    assert ds.data.shape[2:] == (37, 37, 3)
    np.testing.assert_array_equal(ds.data[8, 4], btfkit.read_image(big / "images/v008_l004.exr"))
