"""biped.tune: its keywords are the tune request's fields; a tuned gait walks at its target,
judged at its fixed point or by its transient, on any number of threads; a sweep tunes every
target of its range; bad input raises a ValueError naming the keyword and the rule."""

import inspect

import numpy as np
import pytest

import biped
from conftest import ROOT, message

SMALL = dict(starts=2, steps=3, max_evals=25, seed=3)


def test_keywords_are_the_requests_fields():
    fields = biped.request_fields("tune")
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(biped.tune).parameters) == set(fields)


def test_the_tuned_gait_walks_at_its_target():
    """A tune for 0.85 m/s from velocity-0.9 reaches it within 2 %, and biped.walk of the
    result walks there (judged by its transient, as eq 35: over the file's steps)."""
    t = biped.tune("velocity", 0.85, start="velocity-0.9", steps=6, max_evals=120,
                   continuation=0.0, starts=2, transient=True)
    assert isinstance(t, biped.Tuned) and t.completed
    assert abs(t.relative_error) < 0.02
    w = biped.walk(params=t)
    assert w.completed and len(w.step_records) == 6
    assert w.metrics["steady"]["velocity"] == pytest.approx(0.85, rel=0.02)


def test_the_fixed_point_walks_periodically():
    """Judged at its fixed point, the file starts at x* = P(x*): 30 steps of biped.walk repeat
    the gait, every one at the velocity the tune reports."""
    t = biped.tune("velocity", 0.85, start="velocity-0.9", steps=6, max_evals=120,
                   continuation=0.0, starts=1)
    assert t.settings["fixed_point"] and t.fixed_point_residual < 1e-9
    w = biped.walk(params=t, steps=30)
    assert w.completed
    assert np.allclose(w.steps["x_plus"], w.steps["x_start"], atol=1e-6)
    assert np.allclose(w.steps["velocity"], t.achieved, rtol=0, atol=1e-7)


def test_transient_replays_and_threads(tmp_path):
    # Judged by the transient, the tune's walk is the replay itself.
    t = biped.tune("frequency", 2.5, start="frequency-3.7", threads=1, transient=True, **SMALL)
    t2 = biped.tune("frequency", 2.5, start="frequency-3.7", threads=2, transient=True, **SMALL)
    assert t.parameters == t2.parameters
    assert t.fixed_point_residual is None and not t.settings["fixed_point"]
    w = biped.walk(params=t)
    assert w.metrics["steady"]["frequency"] == t.achieved
    f = tmp_path / "tuned.toml"
    t.save(f)
    assert f.read_text() == t.params_toml()
    assert biped.walk(params=f).step_records == w.step_records


def test_a_tune_under_a_hip_force_walks_under_it():
    """Tuned under a forward hip force, the gait's achieved velocity is the walk's under that
    force (judged by the transient: the walk is the objective's own), and not without it."""
    kw = dict(start="velocity-0.9", transient=True, continuation=0.0, **SMALL)
    t = biped.tune("velocity", 1.0, hip_force=5.0, **kw)
    pushed = biped.walk(params=t, hip_force=5.0)
    assert pushed.metrics["steady"]["velocity"] == t.achieved
    assert biped.walk(params=t).metrics["steady"]["velocity"] != t.achieved


def test_a_tune_starts_from_a_previous_one():
    t = biped.tune("velocity", 0.8, start="velocity-0.9", **SMALL)
    again = biped.tune("velocity", 0.8, start=t, **SMALL)
    assert again.start == "a previous tune"
    # The search starts where the first one ended: no worse than it.
    assert again.start_objective == pytest.approx(t.objective, rel=1e-9, abs=1e-12)
    assert again.objective <= t.objective


def test_a_sweep_tunes_every_target():
    s = biped.tune(sweep="velocity", range="0.8:0.9:0.1", start="velocity-0.9", starts=1,
                   steps=4, max_evals=40, tolerance=0.05)
    assert isinstance(s, biped.TuneSweep) and s.criterion == "velocity"
    assert s.range == "0.8:0.9:0.1"
    assert [r["target"] for r in s.records] == pytest.approx([0.8, 0.9])
    assert s.evaluations == sum(r["evaluations"] for r in s.records)
    for r in s.records:
        reached = r["completed"] and abs(r["relative_error"]) <= 0.05
        assert r["reached"] == reached
        assert (r["target"] in s.reached) == reached
        # Each record's parameters walk the value it reports (the fixed point's last step).
        w = _walk(s.params(r["target"]))
        assert w.steps["velocity"][-1] == pytest.approx(r["achieved"], rel=1e-6)
    # The targets nearest the start are warm-started from their neighbour.
    assert sorted(r["warm_start"] is None for r in s.records) == [False, True]
    assert s.params(0.123) is None


def _walk(p):
    """The walk of a parameters dict (a record's `params`) for its steps."""
    c = p["controller"]
    gains = [c["kp1"], c["kp2"], c["kd1"], c["kd2"], c["alpha"]]
    return biped.walk(q0=p["q0"], dq0=p["dq0"], gains=gains, steps=p["steps"])


SWEEP = dict(sweep="velocity")
ONE = dict(criterion="velocity", target=0.5)

# A keyword, the rule it breaks, and the words of the message that state the rule.
BAD = [
    (dict(criterion="velocity", target=0.0), "target", "must be a finite number > 0, got 0"),
    (dict(criterion="speed", target=1.0), "criterion", "unknown criterion `speed`; the criteria are velocity"),
    (dict(sweep="speed"), "sweep", "unknown criterion `speed`"),
    (dict(), "criterion", "give criterion and target (one tune) or sweep"),
    (dict(criterion="velocity"), "criterion", "needs target"),
    (dict(target=0.5), "target", "needs criterion"),
    (dict(criterion="velocity", target=0.5, sweep="velocity"), "criterion/sweep", "give one of them"),
    (dict(range="0.2:0.9:0.1", **ONE), "range", "needs sweep"),
    (dict(range="0.9:0.2:0.1", **SWEEP), "range", "end 0.2 is below start 0.9"),
    (dict(tolerance=0.0, **SWEEP), "tolerance", "must be a finite number > 0, got 0"),
    (dict(starts=0, **ONE), "starts", "must be at least 1, got 0"),
    (dict(starts=-1, **ONE), "starts", "must be a whole number >= 1, got -1"),
    (dict(starts=100000, **ONE), "starts", "at most 10000, got 100000"),
    (dict(steps=1, **ONE), "steps", "at least 2 when the gait is judged at its fixed point"),
    (dict(steps=100001, transient=True, **ONE), "steps", "at most 100000, got 100001"),
    (dict(seed=-1, **ONE), "seed", "must be a whole number >= 0, got -1"),
    (dict(max_evals=0, **ONE), "max_evals", "must be at least 1, got 0"),
    (dict(threads=0, **ONE), "threads", "must be at least 1, got 0"),
    (dict(w1=-1.0, **ONE), "w1", "must be a finite number >= 0, got -1"),
    (dict(w2=float("nan"), **ONE), "w2", "must be a finite number >= 0, got NaN"),
    (dict(cycle_weight=-0.5, **ONE), "cycle_weight", "must be a finite number >= 0"),
    (dict(rho_weight=-2.0, **ONE), "rho_weight", "must be a finite number >= 0, got -2"),
    (dict(rho_weight=1.0, transient=True, **ONE), "rho_weight/transient", "not with transient"),
    (dict(hip_force=float("inf"), **ONE), "hip_force", "must be a finite number, got inf"),
    (dict(continuation=-1.0, **ONE), "continuation", "must be a finite number >= 0, got -1"),
    (dict(start="velocity-5", **ONE), "start", "`velocity-5` is neither a Table 1 row"),
    (dict(start="missing.toml", **ONE), "start", "missing.toml"),
    (dict(model="nosuch", **ONE), "model", "`nosuch` is neither a generated model"),
]


@pytest.mark.parametrize("kwargs, keyword, rule", BAD)
def test_bad_input_names_the_keyword(kwargs, keyword, rule):
    with pytest.raises(ValueError) as e:
        biped.tune(**kwargs)
    m = message(e)
    assert m.startswith(f"{keyword}: "), m
    assert rule in m, m


def test_an_ilqr_file_is_the_other_kind():
    f = ROOT / "presets/ilqr-vel-0.877-cycle.toml"
    with pytest.raises(ValueError) as e:
        biped.tune("velocity", 0.5, start=f)
    m = message(e)
    assert m.startswith(f"start: {f} is an iLQR controller parameters file"), m


def test_the_direct_method_is_the_default_for_one_target():
    t = biped.tune("frequency", 1.5)
    assert isinstance(t, biped.FixedPointTune)
    assert t.outcome == "reached" and t.stable and t.reached
    assert t.spectral_radius <= t.max_rho == 0.9
    assert abs(t.relative_error) <= 1e-6 and abs(t.achieved - 1.5) <= 1.5e-6
    assert t.fixed_point_residual <= 1e-9
    assert t.seeds and t.seeds[-1]["reached_stable"]
    assert t.to_dict()["method"] == "newton"
    # A Nelder–Mead option asks for Nelder–Mead, whose result says whether it is stable.
    nm = biped.tune("frequency", 1.5, start="velocity-0.9", starts=1, max_evals=60, steps=4)
    assert isinstance(nm, biped.Tuned)
    assert nm.stable is None or nm.stable == (nm.spectral_radius <= 0.9)


@pytest.mark.parametrize("kwargs, word", [
    ({"method": "newton", "starts": 2}, "starts"),
    ({"method": "newton", "transient": True}, "transient"),
    ({"max_rho": 1.5}, "max_rho"),
    ({"method": "gauss"}, "method"),
])
def test_the_direct_methods_bad_keywords_are_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        biped.tune("frequency", 1.5, **kwargs)
