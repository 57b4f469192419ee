"""biped.ocp: keywords → biped_app's OcpRequest → its solve. The plan obeys the problem's
dynamics (semi-implicit Euler of the model's q̈) and box, its cost decreases to the optimum
and its end meets the impact the problem asks for; the conventions and references are the
problem's; bad input names the keyword and the rule."""

import inspect

import numpy as np
import pytest

import biped
from conftest import message


def test_keywords_are_the_requests_fields():
    fields = biped.request_fields("ocp")
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(biped.ocp).parameters) == set(fields)


def test_plan_obeys_the_dynamics():
    o = biped.ocp()
    m = biped.Model()
    n = o.nodes
    assert o.xs.shape == (n + 1, 6) and o.us.shape == (n, 2) and o.gains.shape == (n, 2, 6)
    xs, us, dt = o.xs, o.us, o.params["dt"]
    assert np.array_equal(xs[0], o.params["q0"] + o.params["dq0"])
    ddq = m.forward_dynamics(xs[:-1], us)
    dq = xs[:-1, 3:] + dt * ddq
    q = xs[:-1, :3] + dt * dq
    assert np.allclose(np.hstack([q, dq]), xs[1:], rtol=1e-10, atol=1e-10)
    assert np.all(np.abs(us) <= o.params["u_max"] + 1e-12)
    assert np.allclose(o.foot[:, 0], m.points(xs[:, :3])[:, 5, 0], atol=1e-12)
    assert np.array_equal(o.foot[-1], o.foot_landing)


def test_cost_decreases_and_the_end_meets_the_impact():
    """From the infeasible guess the solver closes the gaps, then every accepted step of a
    feasible iterate lowers the cost, to the converged optimum; the plan ends with the swing
    foot at the ground near the step target."""
    o = biped.ocp()
    assert o.converged and o.status == "Converged"
    rec = o.records
    assert [r["iter"] for r in rec] == list(range(len(rec)))
    assert not rec[0]["feasible"] and rec[-1]["feasible"]
    feasible = [r["cost"] for r in rec if r["feasible"] and r["accepted"]]
    assert len(feasible) > 3
    assert all(b <= a for a, b in zip(feasible, feasible[1:]))
    assert feasible[-1] == pytest.approx(o.cost, rel=1e-9)
    p = o.params
    x, z = o.foot_landing
    assert abs(z - p["ground"]) < 2e-3
    assert abs(x - p["step"]) < 0.01
    assert sum(o.cost_terms.values()) == pytest.approx(o.cost, rel=1e-9)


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


def test_half_convention_halves_the_cost_of_the_same_plan():
    """½·w·r² scales every term by ½: the same plan (to the solvers' tolerance) at half the
    cost."""
    spec = biped.ocp("freq-1.7")
    half = biped.ocp("freq-1.7", convention="half")
    assert spec.params["convention"] == "w*r^2" and half.params["convention"] == "0.5*w*r^2"
    assert half.cost == pytest.approx(spec.cost / 2, rel=1e-6)
    assert np.allclose(half.xs, spec.xs, atol=0.02)


def test_reference_and_overrides():
    """The reference reaches the ground at the last interval (t/N) or the last running node
    (t/(N−1)); the overrides are the problem's, and dt sets N = T/dt."""
    i = biped.ocp(max_iter=1)
    n = biped.ocp(reference="nodes", max_iter=1)
    g = i.params["ground"]
    assert i.params["reference"] == "t/N" and n.params["reference"] == "t/(N-1)"
    assert n.foot_reference[-1] == pytest.approx(g, abs=1e-15)
    assert i.foot_reference[-1] != pytest.approx(g, abs=1e-6)
    assert i.foot_reference[0] == pytest.approx(n.foot_reference[0], abs=1e-15)
    assert i.iterations == 1 and not i.converged
    o = biped.ocp("step-0.117", q0=[-0.3, 0.35, 0.3], dq0=[0.8, -1.4, 5.0], alpha=0.3,
                  step=0.12, horizon=0.3, dt=0.002, crocoddyl_qp=True, max_iter=5)
    p = o.params
    assert p["q0"] == [-0.3, 0.35, 0.3] and p["dq0"] == [0.8, -1.4, 5.0]
    assert (p["alpha"], p["step"], p["horizon"], p["dt"]) == (0.3, 0.12, 0.3, 0.002)
    assert p["qp_th_grad"] == 1e-5 and biped.ocp(max_iter=1).params["qp_th_grad"] == 1e-9
    assert o.nodes == 150 and o.iterations <= 5


def test_params_file(tmp_path):
    f = tmp_path / "ilqr.toml"
    f.write_text("q0 = [-0.34, 0.39, 0.35]\ndq0 = [0.78, -1.45, 5.44]\nalpha = 0.34\nstep = 0.36\nhorizon = 0.421\n")
    o = biped.ocp(params=f)
    r = biped.ocp("vel-0.877")
    assert o.row == str(f)
    assert o.cost == r.cost and np.array_equal(o.us, r.us)


@pytest.mark.parametrize(
    "kwargs, starts",
    [
        (dict(row="vel-9"), "row: "),
        (dict(row="vel-0.877", params="x.toml"), "row/params: give one of them"),
        (dict(params="/nonexistent/x.toml"), "params: "),
        (dict(dt=1.0), "dt: 1 must be positive and at most the horizon T = 0.421 (horizon)"),
        (dict(dt=0.0), "dt: 0 must be positive"),
        (dict(horizon=-1.0), "horizon: T = -1 must be positive"),
        (dict(dt=1e-7), "dt: T/dt = 4210000 nodes, more than"),
        (dict(alpha=float("inf")), "alpha: must be a finite number, got inf"),
        (dict(step=float("nan")), "step: must be a finite number, got NaN"),
        (dict(q0=[1.0, 2.0]), "q0: "),
        (dict(dq0=[1.0, float("inf"), 2.0]), "dq0: value 2 is not finite"),
        (dict(convention="x"), "convention: unknown convention `x`; the conventions are spec, half"),
        (dict(reference="x"), "reference: unknown reference `x`; the references are intervals, nodes"),
        (dict(max_iter=0), "max_iter: must be a whole number >= 1, got 0"),
        (dict(max_iter=True), "max_iter: must be a whole number >= 1"),
        (dict(max_iter=2**33), "max_iter: must be a whole number from 1 to 4294967295, got 8589934592"),
    ],
)
def test_bad_input_names_the_keyword(kwargs, starts):
    with pytest.raises(ValueError) as e:
        biped.ocp(**kwargs)
    assert message(e).startswith(starts)


def test_standard_file_is_named(tmp_path):
    f = tmp_path / "std.toml"
    f.write_text(biped.walk(steps=1).params_toml())
    with pytest.raises(ValueError) as e:
        biped.ocp(params=f)
    assert message(e).startswith("params: ") and "is a standard-controller parameters file" in message(e)
