"""biped.cycle: the step map's fixed point and multipliers equal to `biped cycle --json` to
the last bit, and x* a fixed point of the walk."""

import numpy as np
import pytest

import biped
from conftest import message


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
