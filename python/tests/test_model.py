# btfkit.fit and btfkit.Model against the btf program on the same dataset: `btf fit`,
# `btf synth` and `btf eval`, .ttex files both ways, fits of numpy tensors with a mask.
import numpy as np
import pytest

import btfkit
from conftest import run_btf, with_missing


def assert_same_model(a, b, rtol=1e-4):
    """Two fits of the same data: equal up to float rounding of the Gram sums."""
    assert a.ranks == b.ranks and a.shape == b.shape
    np.testing.assert_allclose(a.U_view, b.U_view, atol=1e-5)
    np.testing.assert_allclose(a.U_light, b.U_light, atol=1e-5)
    np.testing.assert_allclose(a.basis, b.basis, rtol=rtol, atol=rtol * np.abs(a.basis).max())
    np.testing.assert_allclose(a.spectrum_view, b.spectrum_view, rtol=1e-6)
    np.testing.assert_allclose(a.stats.rmse, b.stats.rmse, rtol=1e-4)


@pytest.fixture(scope="module")
def cli_model(dataset_dir, workdir):
    path = workdir / "cli.ttex"
    run_btf("fit", "-q", dataset_dir, "--ranks", "5,3", "--storage", "float", "-o", path)
    return path


def test_fit_equals_btf_fit(dataset_dir, cli_model):
    ours = btfkit.fit(btfkit.Dataset(dataset_dir), ranks=(5, 3))
    theirs = btfkit.Model.load(cli_model)
    assert_same_model(ours, theirs)
    # From numpy: a plain C-contiguous copy of the images with the directions.
    ds = btfkit.Dataset(dataset_dir)
    tensor = np.ascontiguousarray(ds.data)
    assert tensor.base is None
    from_numpy = btfkit.fit(tensor, ranks=(5, 3), views=ds.views, lights=ds.lights)
    assert_same_model(from_numpy, theirs)
    np.testing.assert_allclose(from_numpy.views, theirs.views, atol=1e-9)
    # ds.data itself is recognised as the dataset's tensor (fitted without a copy).
    assert_same_model(btfkit.fit(ds.data, ranks=(5, 3)), theirs)
    # Energy-chosen ranks and HOOI, as btf fit chooses them.
    assert btfkit.fit(ds, energy=0.99).ranks == btfkit.fit(tensor, energy=0.99, views=ds.views,
                                                           lights=ds.lights).ranks
    hooi = btfkit.fit(ds, ranks=(5, 3), hooi=2)
    assert hooi.stats.hooi_sweeps == 2
    assert hooi.stats.residual_energy <= ours.stats.residual_energy * (1 + 1e-6)


def test_model_arrays(dataset_dir):
    ds = btfkit.Dataset(dataset_dir)
    m = btfkit.fit(ds, ranks=(5, 3))
    assert m.ranks == (5, 3, 0) and m.shape == (32, 32, 3) and m.channel_layout == "RGB"
    assert m.U_view.shape == (9, 5) and m.U_light.shape == (5, 3)
    assert m.basis.shape == (5, 3, 32, 32, 3) and m.basis.dtype == np.float32
    for a in (m.U_view, m.U_light, m.basis, m.spectrum_view):
        assert a.base is m and not a.flags.writeable
    np.testing.assert_allclose(m.U_view.T @ m.U_view, np.eye(5), atol=1e-5)
    np.testing.assert_allclose(m.U_light.T @ m.U_light, np.eye(3), atol=1e-5)
    assert m.spectrum_view.shape == (9,) and np.all(np.diff(m.spectrum_view) <= 0)
    assert m.spectrum_light.shape == (5,) and m.spectrum_pixel.shape == (0,)
    assert m.U_pixel is None and m.Z is None
    # D^ = basis x_view U_view x_light U_light, and it is what synthesis gives at the samples
    # (radiance clamped at zero).
    recon = np.einsum("vr,ls,rshwc->vlhwc", m.U_view, m.U_light, m.basis)
    np.testing.assert_allclose(m.synthesize(ds.views[4], ds.lights[2]),
                               np.maximum(recon[4, 2], 0), atol=1e-5)
    err = recon - ds.data
    assert m.stats.residual_energy == pytest.approx(float((err.astype(np.float64) ** 2).sum()),
                                                    rel=1e-3)
    assert m.stats.data_energy == pytest.approx(float((ds.data.astype(np.float64) ** 2).sum()),
                                                rel=1e-5)
    assert m.stats.relative_error == pytest.approx(np.sqrt(m.stats.residual_energy /
                                                           m.stats.data_energy))
    assert m.stored_values == 9 * 5 + 5 * 3 + 15 * 32 * 32 * 3

    # Pixel-mode truncation: the basis is rebuilt from U_pixel and Z.
    p = btfkit.fit(ds, ranks=(5, 3, 6))
    assert p.ranks == (5, 3, 6)
    assert p.U_pixel.shape == (6, 32, 32, 3) and p.Z.shape == (6, 15)
    np.testing.assert_allclose(p.basis.reshape(15, -1), p.Z.T @ p.U_pixel.reshape(6, -1),
                               atol=1e-5)
    assert p.spectrum_pixel.shape == (15,)


def test_ttex_round_trip_between_cpp_and_python(dataset_dir, cli_model, workdir):
    theirs = btfkit.Model.load(cli_model)
    # Python writes back what btf fit wrote (directions pass through unit vectors, so their
    # angles may move in the last bit), and btf synth reads it.
    theirs.save(workdir / "resaved.ttex")
    resaved = btfkit.Model.load(workdir / "resaved.ttex")
    for name in ("U_view", "U_light", "basis", "spectrum_view", "spectrum_light"):
        np.testing.assert_array_equal(getattr(resaved, name), getattr(theirs, name))
    np.testing.assert_allclose(resaved.views, theirs.views, rtol=0, atol=1e-12)
    assert resaved.stats.rmse == theirs.stats.rmse
    for path in (cli_model, workdir / "resaved.ttex"):
        run_btf("synth", "-q", "--model", path, "--view", "40,10", "--light", "35,200", "-o",
                workdir / f"{path.stem}.exr")
    np.testing.assert_array_equal(btfkit.read_image(workdir / "resaved.exr"),
                                  btfkit.read_image(workdir / f"{cli_model.stem}.exr"))
    # A model fitted in Python is read by btf synth (and read back equal).
    ours = btfkit.fit(btfkit.Dataset(dataset_dir), ranks=(4, 2, 5))
    ours.save(workdir / "py.ttex")
    again = btfkit.Model.load(workdir / "py.ttex")
    for name in ("U_view", "U_light", "basis", "U_pixel", "Z", "spectrum_view", "views"):
        np.testing.assert_array_equal(getattr(again, name), getattr(ours, name))
    assert again.stats.psnr_db == ours.stats.psnr_db
    run_btf("synth", "-q", "--model", workdir / "py.ttex", "--view", "40,10", "--light",
            "35,200", "-o", workdir / "py_synth.exr")
    np.testing.assert_array_equal(btfkit.read_image(workdir / "py_synth.exr"),
                                  ours.synthesize((40, 10), (35, 200)).astype(np.float16))


def test_synthesize_equals_btf_synth(cli_model, workdir):
    m = btfkit.Model.load(cli_model)
    for k, (view, light) in enumerate([((40, 10), (35, 200)), ((0, 0), (45, 20)),
                                       ((72, 300), (80, 95))]):
        out = workdir / f"synth_{k}.exr"
        run_btf("synth", "-q", "--model", cli_model, "--view", f"{view[0]},{view[1]}", "--light",
                f"{light[0]},{light[1]}", "-o", out)
        image = m.synthesize(view, light)
        assert image.shape == (32, 32, 3) and image.dtype == np.float32
        # btf synth stores half floats: the same image, rounded the same way.
        np.testing.assert_array_equal(btfkit.read_image(out), image.astype(np.float16))


def test_synthesize_vectorised(cli_model):
    m = btfkit.Model.load(cli_model)
    rng = np.random.default_rng(3)
    views = np.column_stack([rng.uniform(0, 75, 37), rng.uniform(0, 360, 37)])
    lights = np.column_stack([rng.uniform(0, 75, 37), rng.uniform(0, 360, 37)])
    batch = m.synthesize(views, lights)
    assert batch.shape == (37, 32, 32, 3)
    for i in (0, 15, 16, 36):  # across the batches of 16
        np.testing.assert_allclose(batch[i], m.synthesize(views[i], lights[i]), rtol=1e-5,
                                   atol=1e-6)
    # Broadcasting: a grid of 4 views by 3 lights, one light for many views.
    grid = m.synthesize(views[:4, None], lights[None, :3])
    assert grid.shape == (4, 3, 32, 32, 3)
    np.testing.assert_allclose(grid[2, 1], m.synthesize(views[2], lights[1]), rtol=1e-5,
                               atol=1e-6)
    assert m.synthesize(views[:5], (30, 0)).shape == (5, 32, 32, 3)
    out = np.empty((5, 32, 32, 3), np.float32)
    assert m.synthesize(views[:5], (30, 0), out=out) is out
    np.testing.assert_array_equal(out, m.synthesize(views[:5], (30, 0)))


def test_masked_fit_of_a_numpy_tensor(dataset_dir, workdir):
    holes = [(2, 1), (7, 4), (0, 3), (5, 0)]
    ds = btfkit.Dataset(dataset_dir)
    tensor = np.array(ds.data)
    mask = np.ones((9, 5), bool)
    for v, l in holes:
        mask[v, l] = False
        tensor[v, l] = np.nan  # never read: absent samples are not checked or used
    m = btfkit.fit(tensor, ranks=(5, 3), mask=mask, views=ds.views, lights=ds.lights,
                   completion_tolerance=1e-6)
    assert m.stats.missing == 4 and m.stats.completion_iterations > 1
    # The same samples missing from a dataset on disk: btf fit completes them alike.
    folder = with_missing(dataset_dir, workdir / "holes_fit", holes)
    run_btf("fit", "-q", folder, "--ranks", "5,3", "--completion-tolerance", "1e-6",
            "--storage", "float", "-o",
            workdir / "holes.ttex")
    theirs = btfkit.Model.load(workdir / "holes.ttex")
    assert theirs.stats.missing == 4
    assert m.stats.completion_iterations == theirs.stats.completion_iterations
    assert_same_model(m, theirs, rtol=1e-3)
    # The dataset path agrees, and a mask on a dataset removes more samples.
    assert_same_model(btfkit.fit(btfkit.Dataset(folder), ranks=(5, 3),
                                 completion_tolerance=1e-6), theirs, rtol=1e-3)
    more = np.ones((9, 5), bool)
    more[1, 1] = False
    assert btfkit.fit(btfkit.Dataset(folder), ranks=(5, 3), mask=more).stats.missing == 5
    # Completion never writes into the dataset's images.
    np.testing.assert_array_equal(btfkit.Dataset(folder).data[2, 1], 0)
    # The NaNs behind the mask never reached the model.
    assert np.isfinite(m.basis).all() and np.isfinite(m.stats.rmse)
    assert not np.allclose(m.basis, btfkit.fit(ds, ranks=(5, 3)).basis, atol=1e-4)


def test_evaluate_equals_btf_eval(dataset_dir, cli_model, workdir, sampling_file):
    m = btfkit.Model.load(cli_model)
    ds = btfkit.Dataset(dataset_dir)
    e = m.evaluate(ds)
    assert e.methods[0] == "tensortexture" and e.methods[2:] == ["nearest", "blend"]
    assert e.samples.shape == (45, 2) and e.rmse.shape == (45, 4)
    # Synthesis clamps radiance at zero, which can only bring it nearer the (non-negative)
    # data than the fit's reconstruction.
    assert 0.9 * m.stats.rmse < e.summary["tensortexture"]["rmse"] <= m.stats.rmse * (1 + 1e-4)
    r = run_btf("eval", "--model", cli_model, dataset_dir, "--csv", workdir / "eval.csv", "-q")
    assert e.table() in r.stdout
    csv = np.genfromtxt(workdir / "eval.csv", delimiter=",", names=True)
    np.testing.assert_array_equal(e.samples[:, 0], csv["view"])
    columns = [n for n in csv.dtype.names if n.endswith("_rmse")]
    assert [c[:-len("_rmse")] for c in columns] == [n.replace("-", "") for n in e.methods]
    for k, c in enumerate(columns):
        np.testing.assert_allclose(e.rmse[:, k], csv[c], rtol=1e-4, atol=1e-12)
    assert e.csv().splitlines()[0] == (workdir / "eval.csv").read_text().splitlines()[0]
    # Novel directions, scored with the training set's baselines.
    novel = workdir / "novel"
    novel_sampling = workdir / "novel.yaml"
    novel_sampling.write_text("views: [{theta_deg: 45, count: 3, phi_offset_deg: 10}]\n"
                              "lights: [{theta_deg: 30, count: 2, phi_offset_deg: 5}]\n")
    run_btf("capture", "--no-rig", "-q", "--sampling", novel_sampling, "--size", 32, "--spp", 1,
            "--pixel-format", "float", "--seed", 3, "--out", novel)
    held = m.evaluate(btfkit.Dataset(novel), train=ds)
    assert held.samples.shape == (6, 2) and len(held.methods) == 4
    alone = m.evaluate(btfkit.Dataset(novel))
    assert alone.methods == ["tensortexture"]
    assert alone.rmse[:, 0] == pytest.approx(held.rmse[:, 0])
