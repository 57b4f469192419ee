"""biped.ocp: the solve equal to `biped ocp --json` to the last bit; the plan obeys the
problem's dynamics (semi-implicit Euler of the model's q̈) and box."""

import numpy as np
import pytest

import biped
from conftest import message


def assert_same_solve(o, j):
    assert o.iterations == j["iterations"]
    assert o.cost == j["cost"]
    assert o.converged == j["converged"]
    assert o.stop == j["stop"]
    assert list(o.foot_landing) == j["foot_landing"]
    assert o.max_torque == j["max_torque"]
    assert o.nodes == j["nodes"]
    assert o.cost_terms == j["cost_terms"]
    assert o.params == j["params"]
    records = [{k: r[k] for k in o.records[0]} for r in j["records"]]
    assert o.records == records


def test_report_row_equals_cli(cli):
    o = biped.ocp()
    assert_same_solve(o, cli.json("ocp"))
    n = o.nodes
    assert o.xs.shape == (n + 1, 6) and o.us.shape == (n, 2) and o.gains.shape == (n, 2, 6)


def test_options_equal_cli(cli):
    o = biped.ocp("freq-1.7", dt=0.002, convention="half", reference="nodes", alpha=0.3, max_iter=20)
    j = cli.json("ocp", "--row", "freq-1.7", "--dt", "0.002", "--convention", "half",
                 "--reference", "nodes", "--alpha", "0.3", "--max-iter", "20")
    assert_same_solve(o, j)


def test_plan_obeys_the_dynamics():
    o = biped.ocp()
    m = biped.Model()
    xs, us, dt = o.xs, o.us, o.params["dt"]
    assert np.array_equal(xs[0], o.params["q0"] + o.params["dq0"])
    ddq = m.forward_dynamics(xs[:-1], us)
    dq = xs[:-1, 3:] + dt * ddq
    q = xs[:-1, :3] + dt * dq
    assert np.allclose(np.hstack([q, dq]), xs[1:], rtol=1e-10, atol=1e-10)
    assert np.all(np.abs(us) <= 30.0 + 1e-12)
    assert np.allclose(o.foot[:, 0], m.points(xs[:, :3])[:, 5, 0], atol=1e-12)
    assert np.array_equal(o.foot[-1], o.foot_landing)


def rollout(o, m, x0, feedback):
    """The problem's discrete dynamics from x0 under u*ₜ (+ Kₜ(x − x*ₜ)), saturated."""
    x, dt = x0.copy(), o.params["dt"]
    for t in range(len(o.us)):
        u = o.us[t] + (o.gains[t] @ (x - o.xs[t]) if feedback else 0.0)
        dq = x[3:] + dt * m.forward_dynamics(x, np.clip(u, -30.0, 30.0))
        x = np.concatenate([x[:3] + dt * dq, dq])
    return x


def test_gains_stabilise_the_plan():
    """Eq 40's u = u* + K(x − x*) brings a perturbed start back near the plan's end, where
    the open-loop plan drifts away."""
    o, m = biped.ocp(), biped.Model()
    assert np.linalg.norm(rollout(o, m, o.xs[0], False) - o.xs[-1]) < 1e-9
    for d in ([0, 0, 0, 0.05, -0.05, 0.1], [0.01, -0.01, 0.01, 0, 0, 0]):
        x0 = o.xs[0] + np.array(d)
        closed = np.linalg.norm(rollout(o, m, x0, True) - o.xs[-1])
        open_ = np.linalg.norm(rollout(o, m, x0, False) - o.xs[-1])
        assert closed < 0.2 * open_


def test_params_file(tmp_path):
    f = tmp_path / "ilqr.toml"
    f.write_text("q0 = [-0.34, 0.39, 0.35]\ndq0 = [0.78, -1.45, 5.44]\nalpha = 0.34\nstep = 0.36\nhorizon = 0.421\n")
    o = biped.ocp(params=f)
    r = biped.ocp("vel-0.877")
    assert o.cost == r.cost and np.array_equal(o.us, r.us)


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--row", "vel-9"], dict(row="vel-9")),
        (["--dt", "1.0"], dict(dt=1.0)),
        (["--horizon", "-1"], dict(horizon=-1.0)),
        (["--dt", "1e-7"], dict(dt=1e-7)),
        (["--alpha", "inf"], dict(alpha=float("inf"))),
    ],
)
def test_bad_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.ocp(**kwargs)
    assert message(e) == cli.error("ocp", *args)


def test_standard_file_is_named(tmp_path):
    f = tmp_path / "std.toml"
    f.write_text(biped.walk(steps=1).params_toml())
    with pytest.raises(ValueError) as e:
        biped.ocp(params=f)
    assert "is a standard-controller parameters file" in message(e)
