# btfkit.sampling and btfkit.plan against the btf program: the same directions, the same
# schedule.yaml bytes, and the library's error messages.
import numpy as np
import pytest

import btfkit
from conftest import btf_error, run_btf


def test_presets_and_files(sampling_file):
    s = btfkit.sampling("tensortextures-777")
    assert s.name == "tensortextures-777"
    assert s.views.shape == (37, 2) and s.lights.shape == (21, 2)
    assert s.pair_count == 777
    assert s.views.dtype == np.float64
    np.testing.assert_allclose(s.views[0], [0, 0])
    # Ring 15:6 after the pole; ring 50:8 of the lights starts at phi 0.
    np.testing.assert_allclose(s.views[1:7, 0], 15)
    np.testing.assert_allclose(s.views[1:7, 1], np.arange(6) * 60, atol=1e-9)
    np.testing.assert_allclose(s.lights[5:13, 0], 50)
    assert btfkit.sampling("bonn-81").views.shape == (81, 2)

    small = btfkit.sampling(sampling_file)
    assert small.name == "py-small"
    np.testing.assert_allclose(small.views[5], [60, 45])
    np.testing.assert_allclose(small.lights[1:, 1], [20, 110, 200, 290])


def test_plan_writes_what_btf_plan_writes(workdir, sampling_file):
    ours = workdir / "plan_py.yaml"
    theirs = workdir / "plan_cli.yaml"
    schedule = btfkit.plan("arm4", sampling_file, seed=5)
    schedule.save(ours)
    run_btf("plan", "--sampling", sampling_file, "--seed", 5, "-o", theirs)
    assert ours.read_bytes() == theirs.read_bytes()
    assert schedule.to_yaml() == theirs.read_text()

    # 45 pairs; (pole, pole) is below the rig's minimum separation.
    assert len(schedule) + len(schedule.excluded) == 45
    assert [(v, l) for v, l, _ in schedule.excluded] == [(0, 0)]
    assert "minimum separation" in schedule.excluded[0][2]
    steps = schedule.steps
    assert steps.dtype.names == ("view", "light", "turntable", "camera_tilt", "light_azimuth",
                                 "light_tilt", "move_s", "t_s")
    assert steps.shape == (44,)
    # The camera tilt is the view's theta, t_s accumulates the moves and the captures.
    views = btfkit.sampling(sampling_file).views
    np.testing.assert_allclose(steps["camera_tilt"], views[steps["view"], 0], atol=1e-9)
    assert np.all(np.diff(steps["t_s"]) > 0)
    assert steps["move_s"].sum() == pytest.approx(schedule.moves_s, abs=1e-6)
    assert schedule.total_s == pytest.approx(steps["t_s"][-1], abs=1e-3)
    assert schedule.order == "optimized" and schedule.rig == "arm4"
    assert "excluded" in schedule.summary()

    # Round trip through the file, and the naive order is slower.
    again = btfkit.Schedule.load(theirs)
    np.testing.assert_array_equal(again.steps[["view", "light"]], steps[["view", "light"]])
    assert btfkit.plan(sampling=sampling_file, order="naive").total_s > schedule.total_s


def test_plan_and_sampling_errors(workdir):
    with pytest.raises(ValueError) as e:
        btfkit.sampling("tensortextures-778")
    assert str(e.value) == btf_error("plan", "--sampling", "tensortextures-778", "-o",
                                     workdir / "x.yaml")
    with pytest.raises(ValueError, match=r"^order: 'fast' is not"):
        btfkit.plan(order="fast")
    bad = workdir / "bad_sampling.yaml"
    bad.write_text("views: [{theta_deg: 0, count: 1}]\nlights: [{theta_deg: 45, cnt: 4}]\n")
    with pytest.raises(ValueError) as e:
        btfkit.sampling(bad)
    assert str(e.value) == btf_error("plan", "--sampling", bad, "-o", workdir / "x.yaml")
    assert str(bad) in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(FileNotFoundError) as e:
        btfkit.Schedule.load(workdir / "absent.yaml")
    assert str(e.value) == f"{workdir / 'absent.yaml'}: cannot open file"
    with pytest.raises(TypeError):
        btfkit.plan(sampling=3)
