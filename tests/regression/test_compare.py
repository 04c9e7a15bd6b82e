"""The tube comparison, reference files and assert_matches on synthetic traces."""

import numpy as np
import pytest
from fmpy.util import read_csv

from servolab import ConfigurationError
from servolab.regression import (
    Tolerance,
    assert_matches,
    compare,
    read_reference,
    tube_check,
    write_reference,
)


def step_trace(t_edge, t):
    """A unit step at t_edge, the edge sampled twice (values before and after)."""
    t = np.sort(np.append(t, [t_edge, t_edge]))
    k = np.searchsorted(t, t_edge)
    y = (t > t_edge).astype(float)
    y[k + 1:] = 1.0
    return t, y


def test_edge_1us_late_passes_inside_the_window_and_fails_outside():
    grid = np.linspace(0.0, 2e-3, 8001)          # 0.25 us spacing
    t_ref, y_ref = step_trace(1e-3, grid)
    t, y = step_trace(1e-3 + 1e-6, grid)
    inside = tube_check(t_ref, y_ref, t, y, rel=0.002, window=2e-6)
    outside = tube_check(t_ref, y_ref, t, y, rel=0.002, window=0.5e-6)
    assert inside.ok and inside.max_tube_ratio <= 1
    assert not outside.ok
    assert outside.max_violation == pytest.approx(1 - 0.002)
    assert 1e-3 < outside.violation_time < 1e-3 + 1e-6
    # the default window is rel * duration = 4 us: passes
    assert tube_check(t_ref, y_ref, t, y).ok


def test_absolute_tolerance_and_tube_ratio():
    t = np.linspace(0, 1, 101)
    ref = np.sin(2 * np.pi * t)
    res = tube_check(t, ref, t, ref + 1e-3, rel=0.0, abs_tol=2e-3, window=0.0)
    assert res.ok and res.max_tube_ratio == pytest.approx(0.5)
    res = tube_check(t, ref, t, ref + 3e-3, rel=0.0, abs_tol=2e-3, window=0.0)
    assert not res.ok and res.max_violation == pytest.approx(1e-3)


def test_sliding_window_range_matches_brute_force():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 1, 300))
    y = rng.normal(size=300)
    res = tube_check(t, y, t, y, window=0.013)
    for k in range(0, 300, 7):
        sel = np.abs(t - t[k]) <= 0.013
        assert res.band["lower"][k] + res.tolerance == y[sel].min()
        assert res.band["upper"][k] - res.tolerance == y[sel].max()


def test_non_finite_result_fails():
    t = np.linspace(0, 1, 11)
    y = np.zeros(11)
    y[4] = np.nan
    res = tube_check(t, t, t, y)
    assert not res.ok and res.violation_time == pytest.approx(0.4)


def test_reference_round_trip_and_fmpy_format(tmp_path):
    t = np.array([0.0, 0.1, 0.1, 0.2])
    path = write_reference(tmp_path / "r.csv", t, {"a": [0.0, 1 / 3, 2.0, np.pi], "b": [1, 2, 3, 4]},
                           {"kind": "independent", "source": "closed form", "model": "M"})
    ref = read_reference(path)
    assert ref.independent and ref.provenance["source"] == "closed form"
    assert ref.signals["a"][1] == 1 / 3 and list(ref.time) == list(t)
    body = tmp_path / "body.csv"        # after the '#' lines: what fmpy.util.read_csv reads
    body.write_text("".join(line for line in path.read_text().splitlines(True) if not line.startswith("#")))
    traj = read_csv(body)
    assert traj.dtype.names == ("time", "a", "b") and traj["a"][3] == np.pi


@pytest.mark.parametrize("text,message", [
    ('"x","a"\n0,1\n', "first column must be 'time'"),
    ('"time","a"\n0,1\n1\n', r":4: 1 values, the header has 2"),
    ('"time","a"\n0,1\n1,zz\n', r":4: not a number"),
    ('"time","a"\n1,1\n0,1\n', r":4: time decreases"),
])
def test_bad_reference_names_file_and_line(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text("# kind: regression\n" + text)
    with pytest.raises(ConfigurationError, match=message) as info:
        read_reference(path)
    assert "bad.csv" in str(info.value)


def test_assert_matches_names_signal_time_and_distance():
    t = np.linspace(0, 1, 101)
    ref = {"time": t, "x": t.copy(), "y": np.ones_like(t)}
    res = {"time": t, "x": t.copy(), "y": np.where(t > 0.55, 1.1, 1.0)}
    assert_matches(res, ref, signals=["x"])
    with pytest.raises(AssertionError) as info:
        assert_matches(res, ref)
    msg = str(info.value)
    assert "y: outside the tube at t = 0.56" in msg and "by 0.098" in msg and "x:" not in msg
    per_signal = compare(res, ref, {"y": Tolerance(rel=0.2)})
    assert per_signal[0].ok
