# Bad input from Python: a ValueError or an OSError with btfkit's one-line message (the
# same words `btf` prints after "btf: error: "), never a crash.
import numpy as np
import pytest

import btfkit
from conftest import btf_error


@pytest.fixture(scope="module")
def ds(dataset_dir):
    return btfkit.Dataset(dataset_dir)


def one_line(e):
    text = str(e.value)
    assert text and "\n" not in text
    return text


def test_model_files(workdir, dataset_dir):
    absent = workdir / "absent.ttex"
    with pytest.raises(FileNotFoundError) as e:
        btfkit.Model.load(absent)
    assert one_line(e) == btf_error("synth", "--model", absent, "--view", "0,0", "--light",
                                    "0,0", "-o", workdir / "x.exr")
    for name, data in [("foreign.ttex", b"GIF89a" + b"\0" * 64), ("short.ttex", b"BTFTTEX\0")]:
        (workdir / name).write_bytes(data)
        with pytest.raises(ValueError) as e:
            btfkit.Model.load(workdir / name)
        assert one_line(e) == btf_error("synth", "--model", workdir / name, "--view", "0,0",
                                        "--light", "0,0", "-o", workdir / "x.exr")
    with pytest.raises(OSError) as e:
        btfkit.Model.load(workdir)
    assert one_line(e) == f"{workdir}: is a folder, not a model file"
    m = btfkit.fit(btfkit.Dataset(dataset_dir), ranks=(2, 2))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        m.save(workdir / "no" / "such" / "m.ttex")


def test_fit_arguments(ds, dataset_dir, workdir):
    with pytest.raises(ValueError) as e:
        btfkit.fit(ds, ranks=(40, 3))
    assert one_line(e) == "ranks (40, 3): view rank 40 exceeds the 9 views"
    assert btf_error("fit", dataset_dir, "--ranks", "40,3", "-o", workdir / "m.ttex") == \
        "--ranks: " + one_line(e)
    with pytest.raises(ValueError, match=r"^ranks: \(0, 3\) is not \(V, L\) or \(V, L, P\)"):
        btfkit.fit(ds, ranks=(0, 3))
    with pytest.raises(ValueError, match=r"^ranks: '5,3' is not"):
        btfkit.fit(ds, ranks="5,3")
    with pytest.raises(ValueError, match=r"^ranks: \(5, 3, 1, 1\) is not"):
        btfkit.fit(ds, ranks=(5, 3, 1, 1))
    with pytest.raises(ValueError, match="^energy: give ranks or energy, not both"):
        btfkit.fit(ds, ranks=(5, 3), energy=0.9)
    with pytest.raises(ValueError, match=r"^energy: 1.5 is outside \(0, 1\]"):
        btfkit.fit(ds, energy=1.5)
    with pytest.raises(ValueError, match="^energy: 'most' is not a number"):
        btfkit.fit(ds, energy="most")
    with pytest.raises(ValueError, match="^hooi: -1 sweeps"):
        btfkit.fit(ds, hooi=-1)
    with pytest.raises(ValueError, match="^completion_iterations: 0 must be >= 1"):
        btfkit.fit(ds, completion_iterations=0)
    with pytest.raises(ValueError, match=r"^mask: expected shape \(9, 5\) \(views, lights\), got \(5, 9\)"):
        btfkit.fit(ds, mask=np.ones((5, 9), bool))
    with pytest.raises(ValueError, match="^mask: expected a bool array"):
        btfkit.fit(ds, mask=np.ones((9, 5)))
    with pytest.raises(ValueError, match="^views: a Dataset brings its own directions"):
        btfkit.fit(ds, views=ds.views)
    with pytest.raises(ValueError, match="no captured samples to fit"):
        btfkit.fit(ds, mask=np.zeros((9, 5), bool))


def test_fit_numpy_input(ds):
    data = np.array(ds.data)
    with pytest.raises(ValueError, match=r"^data: expected a \(V, L, H, W, C\) array, got shape \(9, 5, 32, 32\)"):
        btfkit.fit(data[..., 0], views=ds.views, lights=ds.lights)
    with pytest.raises(ValueError, match="^data: expected a btfkit.Dataset or"):
        btfkit.fit("dataset", views=ds.views, lights=ds.lights)
    with pytest.raises(ValueError, match="^views: required with a numpy tensor"):
        btfkit.fit(data)
    with pytest.raises(ValueError, match="^lights: 9 view and 5 light directions for data of shape "
                                         r"\(9, 4, 32, 32, 3\)"):
        btfkit.fit(data[:, :4], views=ds.views, lights=ds.lights)
    with pytest.raises(ValueError, match=r"^views\[3\]: \(95, 0\): theta 95 is outside \[0, 90\]"):
        btfkit.fit(data, views=np.vstack([ds.views[:3], [95, 0], ds.views[4:]]), lights=ds.lights)
    with pytest.raises(ValueError, match=r"^views: expected an \(N, 2\) array"):
        btfkit.fit(data, views=ds.views[:, :1], lights=ds.lights)
    bad = data.copy()
    bad[3, 1, 5, 5, 0] = np.inf
    with pytest.raises(ValueError, match=r"^data: sample \(view 3, light 1\) has NaN or infinite"):
        btfkit.fit(bad, ranks=(3, 3), views=ds.views, lights=ds.lights)
    # Coinciding sample directions cannot be triangulated: the library says so.
    with pytest.raises(ValueError, match="coincide"):
        btfkit.fit(data, ranks=(3, 3), views=np.vstack([ds.views[:8], ds.views[7]]),
                   lights=ds.lights)
    # Other dtypes and layouts are accepted (converted, gathered).
    m64 = btfkit.fit(data.astype(np.float64), ranks=(3, 2), views=ds.views, lights=ds.lights)
    mt = btfkit.fit(np.asfortranarray(data), ranks=(3, 2), views=ds.views, lights=ds.lights)
    np.testing.assert_allclose(m64.basis, mt.basis, atol=1e-5)


def test_synthesize_arguments(ds):
    m = btfkit.fit(ds, ranks=(3, 2))
    with pytest.raises(ValueError, match=r"^view: \(91, 0\): theta 91 is outside \[0, 90\] degrees"):
        m.synthesize((91, 0), (0, 0))
    with pytest.raises(ValueError, match=r"^light\[1\]: \(10, 400\): phi 400 is outside \[-360, 360\]"):
        m.synthesize([(0, 0), (0, 0)], [(10, 20), (10, 400)])
    with pytest.raises(ValueError, match=r"^light: expected \(theta, phi\) in degrees or an \(\.\.\., 2\)"):
        m.synthesize((0, 0), (1, 2, 3))
    with pytest.raises(ValueError, match=r"^light: shape \(3, 2\) does not broadcast with view's \(4, 2\)"):
        m.synthesize(np.zeros((4, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="^out: expected a writeable C-contiguous float32 array of shape"):
        m.synthesize((0, 0), (0, 0), out=np.empty((32, 32, 4), np.float32))
    with pytest.raises(ValueError, match="^out: expected a float32"):
        m.synthesize((0, 0), (0, 0), out=np.empty((32, 32, 3)))
    with pytest.raises(ValueError, match="^view: expected"):
        m.synthesize("north", (0, 0))
