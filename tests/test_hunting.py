"""Nonlinear critical speed by release runs (solvers/hunting.py), against the linear analysis.

The seed 004 wheelset (cone, linear Kalker creep) is linear in the small: a released lateral
disturbance y0 decays as exp(Re(lambda) t) of its least damped mode, so the run of T seconds
judged on its last window w (half peak-to-peak above y0/50) turns from "dies out" to "hunts"
where Re(lambda) (T - w) = -ln(50 c), c the projection of the released state on that mode and
its peak factor.  The test allows c between 1/10 and 10 (ln 10 either side of ln 50), and
finds the two speeds where the eigen analysis gives those growth rates.
"""
import json
import math

import pytest

from modelgen import load_model
from solvers import hunting
from solvers import stability as st
from solvers.cli import main


@pytest.fixture(scope="module")
def wheelset():
    return load_model("wheelset")


def _speed_with_growth(model, sigma, v_lo, v_hi):
    """The speed (m/s) in [v_lo, v_hi] at which the least damped mode grows at sigma (1/s)."""
    speed, _, _, below = st.lowest_unstable(lambda v: st.max_real_part(model, v) > sigma, v_lo, v_hi,
                                            v_hi - v_lo, 0.01 * st.KMH)
    assert speed is not None and not below
    return speed


def test_linear_wheelset_boundary_lies_where_the_decay_fills_the_run(wheelset):
    T, w, y0 = 20.0, 2.0, 1e-3
    linear = st.critical_speed(wheelset)  # 424.3 km/h (README)
    found = hunting.nonlinear_critical_speed(wheelset, disturbance=y0, duration=T, window=w,
                                             v_min=300 * st.KMH, step=20 * st.KMH, tol=0.25 * st.KMH)
    assert found.dof == "wheelset.y" and found.threshold == pytest.approx(y0 / 50)
    lo, hi = found.bracket
    assert hi - lo <= 0.25 * st.KMH
    fastest = _speed_with_growth(wheelset, -(math.log(50) - math.log(10)) / (T - w), 400 * st.KMH, linear.speed)
    slowest = _speed_with_growth(wheelset, -(math.log(50) + math.log(10)) / (T - w), 400 * st.KMH, linear.speed)
    # measured: 421.6 km/h within [420.1, 423.2] km/h, below the linear 424.3 km/h
    assert slowest - 0.25 * st.KMH <= found.speed <= fastest + 0.25 * st.KMH
    assert found.speed < linear.speed
    # the runs on either side of the bracket say what the bisection concluded
    by_speed = {r.speed: r for r in found.runs}
    assert by_speed[hi].hunting and not by_speed[lo].hunting


def test_a_longer_run_moves_the_boundary_towards_the_linear_critical_speed(wheelset):
    """Re(lambda) = -ln(50 c)/(T - w) -> 0 as T grows: the release-run boundary approaches
    the eigenvalue boundary from below (linear system)."""
    linear = st.critical_speed(wheelset)
    kw = dict(disturbance=1e-3, v_min=400 * st.KMH, step=10 * st.KMH, tol=0.1 * st.KMH)
    short = hunting.nonlinear_critical_speed(wheelset, duration=10.0, **kw)
    long = hunting.nonlinear_critical_speed(wheelset, duration=40.0, **kw)
    assert short.speed < long.speed < linear.speed


def test_bad_requests_are_refused(wheelset):
    with pytest.raises(ValueError, match="no DOF 'frame.y'"):
        hunting.hunting_run(wheelset, 100 * st.KMH, dof="frame.y")
    with pytest.raises(ValueError, match="window"):
        hunting.hunting_run(wheelset, 100 * st.KMH, duration=2.0, window=2.0)


def test_cli_reports_the_nonlinear_beside_the_linear_critical_speed(capsys):
    assert main(["critical-speed", "wheelset", "--min", "400", "--nonlinear", "1mm", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["nonlinear"]["disturbance"] == pytest.approx(1e-3)
    assert out["nonlinear"]["nonlinear_critical_speed_kmh"] < out["critical_speed_kmh"]
    assert main(["critical-speed", "wheelset", "--nonlinear", "1kg"]) == 2
    assert "--nonlinear '1kg': '1 kg' is not a length" in capsys.readouterr().err
