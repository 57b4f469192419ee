"""biped.transition: keywords → biped_app's TransitionRequest → its search. A first step
planned into a forced gait walks into it: the gait's own controller walks on from the state
the transition leaves after its first impact; bad input names the keyword and the rule."""

import inspect

import numpy as np
import pytest

import biped
from conftest import ROOT, message


def test_keywords_are_the_requests_fields():
    fields = biped.request_fields("transition")
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(biped.transition).parameters) == set(fields)


def test_one_candidate_walks_into_the_gait():
    """Under −30 N the library's gait for that force is the one planned under −30 N; the one
    candidate plans a clear step and walks all 5 steps, and from its state after the first
    impact the gait's iLQR controller (the library's impact policy, the same force) walks the
    remaining 4."""
    r = biped.transition(-30.0, alpha=[0.4], step_length=[0.15], horizon=[0.5], steps=5)
    assert r.gait == "ilqr-robust-0.8-force-30" and r.gait_plan_force == -30.0
    assert r.then == "ilqr" and r.hip_force == -30.0
    s = r.settings
    assert (s["alphas"], s["step_lengths"], s["horizons"]) == ([0.4], [0.15], [0.5])
    assert (s["z_min"], s["weight"], s["max_iter"], s["walk_steps"]) == (-0.008, 1e7, 400, 5)
    (c,) = r.results
    assert r.candidates == 1 and r.best == c and r.ranked == [c]
    assert (c["alpha"], c["step"], c["horizon"]) == (0.4, 0.15, 0.5)
    assert c["feasible"] and c["plan_walks"] and c["steps_walked"] == 5
    assert r.walked == r.plans_walk == r.feasible == 1 and r.best_steps_walked == 5
    assert c["z_lowest"] >= s["z_min"] - 5e-4
    t_down, x_down = c["touchdown"]
    assert 0 < t_down <= 0.5 and x_down > 0
    # The library's start: the x0 of its gait for 0 N, robust-0.8.
    robust = biped.ilqr_walk("robust-0.8", steps=1, sample_dt=None)
    assert np.array_equal(r.start, robust.xs[0])
    gait = ROOT / "presets/forced/ilqr-robust-0.8-force-30.toml"
    w = biped.ilqr_walk(params=gait, steps=4, hip_force=-30.0, impact=r.impact,
                        x_start=c["x_plus"], sample_dt=None)
    assert w.completed and len(w.steps["x_start"]) == 4


def test_a_named_gait_from_a_start_state_under_the_mpc():
    x = [-0.2183, 0.2970, 1.0116, 1.6265, 0.7045, 1.6171]
    r = biped.transition(
        -51.0, gait="ilqr-robust-0.8-force-51", x_start=x, alpha=[1.0], step_length=[0.25],
        horizon=[0.35], steps=3, then="mpc", iterations=200,
    )
    assert r.gait == "ilqr-robust-0.8-force-51" and r.then == "mpc"
    assert np.array_equal(r.start, x) and r.settings["max_iter"] == 200
    (c,) = r.results
    assert c["iterations"] <= 200
    # A walk with an impact leaves its state after it; one that fell before has none.
    assert (c["x_plus"] is None) == (c["steps_walked"] == 0)
    assert r.walked == (c["steps_walked"] == 3) and r.best_steps_walked == c["steps_walked"]


@pytest.mark.parametrize(
    "kwargs, starts",
    [
        (dict(horizon=[3.0]), "horizon: 3 is outside [0.05, 2] s"),
        (dict(alpha=[]), "alpha: needs at least one value"),
        (dict(step_length=[0.0]), "step_length: 0 is outside [0.01, 1] m"),
        (dict(alpha=[0.1] * 22, step_length=[0.1] * 22, horizon=[0.3] * 22),
         "alpha, step_length, horizon: 10648 candidates, at most 10000"),
        (dict(gait="fast"), "gait: "),
        (dict(hip_force=2e4), "hip_force: "),
        (dict(hip_force=float("nan")), "hip_force: "),
        (dict(clearance=-0.02), "clearance: -0.02 is outside the clearance's range -0.01 … 0.1 m"),
        (dict(clearance_weight=-1.0), "clearance_weight: -1 is outside the clearance weight's range 0 … 1e12"),
        (dict(clearance_weight=1.7e308), "clearance_weight: 1.7e308 is outside"),
        (dict(x_start=[1e308, 0, 0, 0, 0, 0]), "x_start: value 1: 1e308 is outside the joint angle's range"),
        (dict(then="pd"), "then: unknown player `pd`; the players are ilqr, mpc"),
        (dict(iterations=0), "iterations: must be a whole number >= 1, got 0"),
        (dict(iterations=10_001), "iterations: must be a whole number from 1 to 10000, got 10001"),
        (dict(steps=0), "steps: must be at least 1, got 0"),
        (dict(x_start=[1.0, 2.0]), "x_start: "),
        (dict(x_start=[0, 0, 0, 0, 0, float("inf")]), "x_start: value 6 is not finite"),
        (dict(schedule="nofile.toml"), "schedule: "),
    ],
)
def test_bad_input_names_the_keyword(kwargs, starts):
    with pytest.raises(ValueError) as e:
        biped.transition(**kwargs)
    assert message(e).startswith(starts)


def test_a_schedule_whose_bands_leave_forces_unserved_is_refused(tmp_path):
    # Every force has a gait (the bands meet, the lowest has no `from`): a file that leaves
    # forces below -10 N without one is refused when it is read, naming the keyword and line.
    f = tmp_path / "one.toml"
    f.write_text('[[gait]]\nparams = "robust-0.8"\nimpact = "periodic"\nfrom = -10.0\n')
    with pytest.raises(ValueError) as e:
        biped.transition(-30.0, schedule=str(f))
    m = message(e)
    assert m.startswith("schedule ") and "(line 1): gait 1: no gait serves the forces in [-inf, -10) N" in m, m
