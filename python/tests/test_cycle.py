"""biped.cycle: the step map's fixed point and multipliers equal to `biped cycle --json` to
the last bit, and x* a fixed point of the walk."""

import numpy as np
import pytest

import biped
from conftest import ROOT, message


def test_equals_cli(cli):
    c = biped.cycle(basin_iterations=0)
    j = cli.json("cycle", "--basin-iterations", "0", "--quiet")
    assert c.converged and j["converged"]
    assert np.array_equal(c.fixed_point, j["fixed_point"])
    assert c.residual == j["residual"] and c.newton_iterations == j["newton_iterations"]
    assert c.newton_stop == j["newton_stop"]
    assert np.array_equal(c.multipliers, [m["re"] + 1j * m["im"] for m in j["multipliers"]])
    assert c.spectral_radius_fd == j["spectral_radius_fd"] and c.stable == j["stable"]
    assert np.array_equal(c.jacobian_fd, j["jacobian_fd"])
    assert np.array_equal(c.indicator_jacobian_fd, j["indicator_jacobian_fd"])
    assert c.gait == {k: j[k] for k in ("velocity", "step_length", "step_time", "frequency")}
    assert c.gait_sensitivity_norm == j["gait_sensitivity_norm"]
    assert c.basin is None and j["basin"] is None
    assert_same_analytic(c, j)
    assert c.controller == "standard" and c.impact_policy is None and c.plan is None


def assert_same_analytic(c, j, tol=1e-5):
    assert c.spectral_radius == j["spectral_radius"]
    assert np.array_equal(c.multipliers_analytic, [m["re"] + 1j * m["im"] for m in j["multipliers_analytic"]])
    assert np.array_equal(c.jacobian, j["jacobian"])
    assert np.array_equal(c.indicator_jacobian, j["indicator_jacobian"])
    # The analytic Jacobian (variational equations, saltation matrix) is the central
    # differences' to their truncation error (relative to the largest entry).
    assert np.abs(c.jacobian - c.jacobian_fd).max() <= tol * np.abs(c.jacobian).max()
    assert c.spectral_radius == pytest.approx(c.spectral_radius_fd, rel=10 * tol)


def test_fixed_point_walks_in_place():
    """A walk started at x* comes back to x* after each step; the multipliers are the
    eigenvalues of the Jacobian."""
    c = biped.cycle(basin_iterations=0)
    w = biped.walk(x_start=c.fixed_point, steps=3, rtol=1e-11, atol=1e-13)
    assert np.allclose(w.steps["x_plus"], c.fixed_point, atol=1e-8)
    assert w.metrics["steady"]["velocity"] == pytest.approx(c.gait["velocity"], rel=1e-8)
    eig = np.linalg.eigvals(c.jacobian_fd)
    assert np.allclose(np.sort(np.abs(eig)), np.sort(np.abs(c.multipliers)), atol=1e-9)
    assert c.spectral_radius_fd == pytest.approx(np.abs(eig).max(), rel=1e-9)


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--row", "velocity-7"], dict(row="velocity-7")),
        (["--rtol", "0"], dict(rtol=0.0)),
        (["--warmup", "1001"], dict(warmup=1001)),
        (["--basin-steps", "0"], dict(basin_steps=0)),
    ],
)
def test_bad_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.cycle(**kwargs)
    assert message(e) == cli.error("cycle", *args)


ILQR_ARGS = ["--basin-iterations", "0", "--quiet"]
ILQR_KW = dict(basin_iterations=0)


def assert_same_ilqr_cycle(c, j):
    assert c.converged and j["converged"]
    assert c.controller == j["controller"] == "ilqr"
    assert c.impact_policy == j["impact_policy"]
    assert c.plan == j["plan"] and c.ilqr_params == j["params"]
    assert c.periodic_gains == j.get("periodic_gains")
    assert np.array_equal(c.fixed_point, j["fixed_point"])
    assert c.residual == j["residual"] and c.newton_iterations == j["newton_iterations"]
    assert np.array_equal(c.multipliers, [m["re"] + 1j * m["im"] for m in j["multipliers"]])
    assert np.array_equal(c.jacobian_fd, j["jacobian_fd"])
    assert c.spectral_radius_fd == j["spectral_radius_fd"]
    assert c.gait_sensitivity_norm == j["gait_sensitivity_norm"]
    # The iLQR controller reads its plan piecewise linearly in q1 (1 ms nodes): its step map
    # is only piecewise smooth, and the central differences straddle the kinks.
    assert_same_analytic(c, j, tol=2e-3)


def test_ilqr_preset_equals_cli(cli):
    c = biped.cycle(ilqr="freq-1.7-cycle", **ILQR_KW)
    assert_same_ilqr_cycle(c, cli.json("cycle", "--ilqr", "freq-1.7-cycle", *ILQR_ARGS))
    assert c.impact_policy == "periodic" and c.stable
    assert c.periodic_gains["sweeps"] > 0


def test_ilqr_file_hold_equals_cli(cli):
    f = ROOT / "presets/ilqr-freq-1.7-cycle.toml"
    c = biped.cycle(ilqr=f, impact="hold", **ILQR_KW)
    assert_same_ilqr_cycle(c, cli.json("cycle", "--ilqr", f, "--impact", "hold", *ILQR_ARGS))
    assert c.periodic_gains is None
    # The kept plan's fixed point walks in place under the iLQR controller.
    w = biped.ilqr_walk("freq-1.7-cycle", impact="hold", x_start=c.fixed_point, steps=2, rtol=1e-9, atol=1e-11)
    assert np.allclose(w.steps["x_plus"], c.fixed_point, atol=1e-6)


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--ilqr", "vel-9"], dict(ilqr="vel-9")),
        (["--row", "velocity-0.9", "--ilqr", "vel-0.877"], dict(row="velocity-0.9", ilqr="vel-0.877")),
        (["--params", "p.toml", "--ilqr", "vel-0.877"], dict(params="p.toml", ilqr="vel-0.877")),
        (["--ilqr", "/no/such/file.toml"], dict(ilqr="/no/such/file.toml")),
        (["--ilqr", str(ROOT / "presets/standard-matched-0.88.toml")],
         dict(ilqr=ROOT / "presets/standard-matched-0.88.toml")),
        (["--impact", "hold"], dict(impact="hold")),
    ],
)
def test_bad_ilqr_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.cycle(**kwargs)
    assert message(e) == cli.error("cycle", *args)


def test_bad_impact_raises_the_cli_message(cli):
    with pytest.raises(ValueError) as e:
        biped.cycle(ilqr="vel-0.877", impact="replan")
    assert message(e).startswith(cli.error("cycle", "--ilqr", "vel-0.877", "--impact", "replan"))
