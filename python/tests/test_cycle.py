"""biped.cycle: its keywords are the fields of the application layer's cycle request (the
parity test); a stable catalogue gait has its multipliers inside the unit circle, the analytic
Jacobian is the central differences' and x* a fixed point of a walked step; the warm-up starts
Newton's method where the walk is after it; the basin estimate reproducible per seed; bad
input raises a ValueError naming the keyword and the rule."""

import inspect

import numpy as np
import pytest

import biped
from conftest import ROOT, message

ILQR_FILE = ROOT / "presets/ilqr-freq-1.7-cycle.toml"
STANDARD_FILE = ROOT / "presets/standard-matched-0.88.toml"


def test_keywords_are_the_requests_fields():
    fields = biped.request_fields("cycle")
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(biped.cycle).parameters) == set(fields)


def assert_analytic_is_fd(c, tol=1e-5):
    # The analytic Jacobian (variational equations, saltation matrix) is the central
    # differences' to their truncation error (relative to the largest entry).
    assert np.abs(c.jacobian - c.jacobian_fd).max() <= tol * np.abs(c.jacobian).max()
    assert c.spectral_radius == pytest.approx(c.spectral_radius_fd, rel=10 * tol)


def test_a_stable_catalogue_gait():
    """Table 1's velocity-0.9 is a stable cycle: every multiplier inside the unit circle, the
    gait sensitivity norm finite, the gait at x* the row's 0.888 m/s."""
    c = biped.cycle(basin_iterations=0)
    assert c.converged and c.failure is None
    assert c.row == "velocity-0.9" and c.params_file is None and c.controller == "standard"
    assert c.model == "three_link" and c.impact_policy is None and c.plan is None
    assert c.residual < 1e-8 < c.start_residual
    assert np.all(np.abs(c.multipliers) < 1)
    assert 0 < c.spectral_radius_fd < 1 and c.stable
    assert c.spectral_radius_fd == pytest.approx(np.abs(c.multipliers).max(), rel=1e-12)
    assert c.gait_sensitivity_norm > 0 and c.basin is None
    assert c.gait["velocity"] == pytest.approx(0.888, abs=0.01)
    assert c.gait["velocity"] == pytest.approx(c.gait["step_length"] / c.gait["step_time"])
    assert_analytic_is_fd(c)


def test_fixed_point_walks_in_place():
    """A walk started at x* comes back to x* after each step; the multipliers are the
    eigenvalues of the Jacobian."""
    c = biped.cycle(basin_iterations=0)
    w = biped.walk(x_start=c.fixed_point, steps=3, rtol=1e-11, atol=1e-13)
    assert np.allclose(w.steps["x_plus"], c.fixed_point, atol=1e-8)
    assert w.metrics["steady"]["velocity"] == pytest.approx(c.gait["velocity"], rel=1e-8)
    eig = np.linalg.eigvals(c.jacobian_fd)
    assert np.allclose(np.sort(np.abs(eig)), np.sort(np.abs(c.multipliers)), atol=1e-9)


def test_the_warm_up_starts_where_the_walk_is():
    """Newton's method starts at the post-impact state of the warm-up's last step, nearer the
    cycle after 20 steps of the stable gait, and finds the same fixed point."""
    home = biped.cycle(basin_iterations=0)
    c = biped.cycle(warmup=20, basin_iterations=0)
    w = biped.walk(steps=20, rtol=1e-11, atol=1e-13)
    assert c.warmup_steps == 20
    assert np.allclose(c.start, w.steps["x_plus"][-1], atol=1e-9)
    assert c.start_residual < home.start_residual
    assert np.allclose(c.fixed_point, home.fixed_point, atol=1e-8)


def test_one_newton_step_is_no_fixed_point():
    c = biped.cycle(newton_iterations=1, basin_iterations=0)
    assert not c.converged and c.fixed_point is None and c.multipliers is None
    assert c.newton_iterations == 1 and c.best_iterate is not None
    assert "did not converge" in c.failure
    assert c.stable is None and c.gait is None


def test_the_basin_is_reproducible_per_seed():
    kw = dict(basin_iterations=2, basin_random=2, basin_steps=8)
    a = biped.cycle(seed=3, **kw)
    again = biped.cycle(seed=3, **kw)
    other = biped.cycle(seed=4, **kw)
    b = a.basin
    assert b == again.basin
    labels = [d["label"] for d in b["directions"]]
    assert labels[-2:] == ["random 1", "random 2"]
    assert b["smallest"] == min(d["size"] for d in b["directions"])
    assert b["walks"] <= len(labels) * (2 + 2) and b["seed"] == 3 and b["steps"] == 8
    # The eigenvectors are the same whatever the seed; the random directions are not.
    same = [d for d in b["directions"] if d["multiplier"] is not None]
    assert same == [d for d in other.basin["directions"] if d["multiplier"] is not None]
    assert b["directions"][-1]["direction"] != other.basin["directions"][-1]["direction"]


def test_ilqr_preset_is_stable_with_its_periodic_gains():
    c = biped.cycle(ilqr="freq-1.7-cycle", basin_iterations=0)
    assert c.converged and c.stable and c.controller == "ilqr" and c.row == "freq-1.7-cycle"
    assert c.impact_policy == "periodic" and c.periodic_gains["sweeps"] > 0
    assert c.plan["converged"] and c.ilqr_params["horizon"] == c.params["horizon"]
    # The iLQR controller reads its plan piecewise linearly in q1 (1 ms nodes): its step map
    # is only piecewise smooth, and the central differences straddle the kinks.
    assert_analytic_is_fd(c, tol=2e-3)


def test_ilqr_file_hold_walks_in_place():
    """With the plan's own gains the periodic gains are absent; the kept plan's fixed point
    walks in place under the iLQR controller."""
    c = biped.cycle(ilqr=ILQR_FILE, impact="hold", basin_iterations=0)
    assert c.converged and c.params_file == "ilqr-freq-1.7-cycle" and c.row is None
    assert c.impact_policy == "hold" and c.periodic_gains is None
    w = biped.ilqr_walk("freq-1.7-cycle", impact="hold", x_start=c.fixed_point, steps=2,
                        rtol=1e-9, atol=1e-11)
    assert np.allclose(w.steps["x_plus"], c.fixed_point, atol=1e-6)
    # A string naming the file is the file.
    s = biped.cycle(ilqr=str(ILQR_FILE), impact="hold", basin_iterations=0)
    assert np.array_equal(s.fixed_point, c.fixed_point)


def test_a_standard_parameters_file():
    c = biped.cycle(params=STANDARD_FILE, basin_iterations=0)
    assert c.params_file == "standard-matched-0.88" and c.row is None
    assert c.params["controller"]["kind"] == "standard" and c.ilqr_params is None


# A keyword, the rule it breaks, and the words of the message that state the rule.
BAD = [
    (dict(row="velocity-7"), "row", "unknown row `velocity-7`; the rows of Table 1 are"),
    (dict(row="velocity-7"), "row", "(iLQR rows and presets: ilqr)"),
    (dict(ilqr="vel-9"), "ilqr", "unknown row `vel-9`"),
    (dict(row="velocity-0.9", params="p.toml"), "row/params", "give one of them"),
    (dict(row="velocity-0.9", ilqr="vel-0.877"), "row/ilqr", "give one of them"),
    (dict(params="p.toml", ilqr="vel-0.877"), "params/ilqr", "give one of them"),
    (dict(ilqr="/no/such/file.toml"), "ilqr", "cannot read parameters file /no/such/file.toml"),
    (dict(ilqr=STANDARD_FILE), "ilqr", "is a standard-controller parameters file"),
    (dict(params=ILQR_FILE), "params", "is an iLQR controller parameters file"),
    (dict(params="/no/such/file.toml"), "params", "cannot read parameters file"),
    (dict(impact="hold"), "impact", "needs ilqr: the standard controller has no impact policy"),
    (dict(ilqr="vel-0.877", impact="replan"), "impact", "`replan` is not a fixed controller"),
    (dict(ilqr="vel-0.877", impact="nope"), "impact", "`nope` is not a fixed controller's"),
    (dict(rtol=0.0), "rtol", "must be a finite number > 0, got 0"),
    (dict(atol=np.nan), "atol", "must be a finite number >= 0, got NaN"),
    (dict(warmup=1001), "warmup", "must be a whole number from 0 to 1000, got 1001"),
    (dict(newton_iterations=0), "newton_iterations", "must be a whole number from 1 to 1000, got 0"),
    (dict(basin_iterations=61), "basin_iterations", "must be a whole number from 0 to 60, got 61"),
    (dict(basin_random=-1), "basin_random", "must be a whole number from 0 to 1000, got -1"),
    (dict(basin_steps=0), "basin_steps", "must be a whole number from 1 to 10000, got 0"),
    (dict(seed=-1), "seed", "must be a whole number >= 0, got -1"),
]


@pytest.mark.parametrize("kwargs, keyword, rule", BAD)
def test_bad_input_names_the_keyword(kwargs, keyword, rule):
    with pytest.raises(ValueError) as e:
        biped.cycle(**kwargs)
    m = message(e)
    assert m.startswith(f"{keyword}: "), m
    assert rule in m, m
