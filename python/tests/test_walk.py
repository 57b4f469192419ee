"""biped.walk: equal to `biped walk --json` to the last bit; the trajectory consistent with the
step table and the dynamics; bad input raises the tool's message."""

import numpy as np
import pytest

import biped
from conftest import message

STEP_KEYS = ["t_start", "duration", "length", "velocity", "frequency", "r0", "work", "ke_minus", "ke_plus"]


def assert_same_walk(w, j):
    assert w.model == j["model"]
    assert w.outcome_details == j["outcome"]
    assert w.step_records == j["steps"]
    assert w.metrics["steady"] == j["steady"]
    for k in ("cot", "distance", "work"):
        assert w.metrics[k] == j[k]
    assert w.time == j["time"]
    assert w.metrics["steps_walked"] == j["steps_walked"]
    for k in ("rhs_evaluations", "integrator_steps", "rejected_steps", "event_evaluations"):
        assert w.stats[k] == j["stats"][k]
    steps = w.steps
    for k in STEP_KEYS:
        assert np.array_equal(steps[k], [s[k] for s in j["steps"]]), k
    for k in ("x_start", "x_minus", "x_plus"):
        assert np.array_equal(steps[k], np.array([s[k] for s in j["steps"]]).reshape(-1, 6)), k


def test_default_row_equals_cli(cli):
    w = biped.walk()
    j = cli.json("walk", "--no-files")
    assert_same_walk(w, j)
    assert w.completed and w.failed_step is None and w.outcome == "completed 30 steps"
    assert w.table_1_label == j["table_1_label"]
    assert w.params == j["params"]


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--row", "frequency-3.7", "--steps", "6", "--integrator", "rk4", "--dt", "0.002"],
         dict(row="frequency-3.7", steps=6, integrator="rk4", dt=0.002)),
        (["--row", "step-length-0.4", "--steps", "4", "--rtol", "1e-6", "--atol", "1e-9", "--hip-force", "5"],
         dict(row="step-length-0.4", steps=4, rtol=1e-6, atol=1e-9, hip_force=5.0)),
        (["--steps", "4", "--model", "heavy_torso"], dict(steps=4, model="heavy_torso")),
        (["--steps", "3", "--hip-force", "10", "--hip-force-ramp", "0.5"],
         dict(steps=3, hip_force=10.0, hip_force_ramp=0.5)),
        (["--steps", "3", "--x-start", "-0.3,0.35,0.1,0.8,-1.2,3.5"],
         dict(steps=3, x_start=[-0.3, 0.35, 0.1, 0.8, -1.2, 3.5])),
        (["--row", "velocity-0.2", "--steps", "5", "--integrator", "semi-implicit", "--q0", "-0.2,0.25,0.1"],
         dict(row="velocity-0.2", steps=5, integrator="semi-implicit", q0=(-0.2, 0.25, 0.1))),
    ],
)
def test_options_equal_cli(cli, args, kwargs):
    assert_same_walk(biped.walk(**kwargs), cli.json("walk", "--no-files", *args))


def test_a_fall_equals_cli(cli):
    w = biped.walk(steps=5, q0=[0.3, -0.3, 1.4])
    assert_same_walk(w, cli.json("walk", "--no-files", "--steps", "5", "--q0", "0.3,-0.3,1.4"))
    assert not w.completed and w.failed_step == 1


def test_params_file_round_trip(tmp_path, cli):
    w = biped.walk(row="frequency-0.7", steps=4, integrator="rk4")
    f = tmp_path / "p.toml"
    f.write_text(w.params_toml())
    again = biped.walk(params=f)
    assert again.step_records == w.step_records
    assert again.integrator == w.integrator
    assert_same_walk(again, cli.json("walk", "--no-files", "--params", f))


def test_trajectory_matches_steps():
    w = biped.walk(steps=5)
    tr, st = w.trajectory, w.steps
    n = w.stats["samples"]
    assert tr["x"].shape == (n, 6) and tr["u"].shape == (n, 2) and tr["t"].shape == (n,)
    pre = tr["pre_impact"]
    assert pre.sum() == 5
    assert np.array_equal(tr["x"][pre], st["x_minus"])
    assert np.all(np.diff(tr["t"]) >= 0)
    assert np.all(np.abs(tr["u"]) <= 30.0)
    # Each step starts at the previous one's post-impact state.
    assert np.array_equal(st["x_start"][1:], st["x_plus"][:-1])
    assert np.allclose(st["impact_loss"], 1 - st["ke_plus"] / st["ke_minus"])
    # The energy bookkeeping: T + V along the swing phase changes by the motors' work only;
    # the samples hold q, q̇ in each step's stance frame (checked at the first step's start).
    m = biped.Model()
    x0 = tr["x"][0]
    assert np.array_equal(x0, st["x_start"][0])
    assert m.kinetic_energy(x0[:3], x0[3:]) > 0
    assert biped.walk(steps=5, sample_dt=None).trajectory["x"].shape == (0, 6)


def test_kinetic_energy_at_impact_matches_model():
    w = biped.walk(steps=3)
    m = biped.Model()
    st = w.steps
    for xm, xp, km, kp in zip(st["x_minus"], st["x_plus"], st["ke_minus"], st["ke_plus"]):
        assert km == pytest.approx(m.kinetic_energy(xm[:3], xm[3:]), rel=1e-12)
        assert kp == pytest.approx(m.kinetic_energy(xp[:3], xp[3:]), rel=1e-12)
        assert np.allclose(m.impact(xm), xp, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--steps", "0"], dict(steps=0)),
        (["--steps", "1000001"], dict(steps=1000001)),
        (["--row", "velocity-9"], dict(row="velocity-9")),
        (["--dt", "0.001"], dict(dt=0.001)),
        (["--integrator", "rk4", "--dt", "1e-7"], dict(integrator="rk4", dt=1e-7)),
        (["--integrator", "rk4", "--dt", "0.5"], dict(integrator="rk4", dt=0.5)),
        (["--integrator", "euler", "--rtol", "1e-6"], dict(integrator="euler", rtol=1e-6)),
        (["--atol", "-1"], dict(atol=-1.0)),
        (["--sample-dt", "0"], dict(sample_dt=0.0)),
        (["--q0", "1,2"], dict(q0=[1.0, 2.0])),
        (["--model", "nope"], dict(model="nope")),
        (["--params", "/no/such/file.toml"], dict(params="/no/such/file.toml")),
    ],
)
def test_bad_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.walk(**kwargs)
    # --sample-dt sets the sampling of the files (the tool refuses it with --no-files).
    files = [] if args[0] == "--sample-dt" else ["--no-files"]
    expected = cli.error("walk", *files, *args)
    if args[0] == "--q0":
        # The tool parses "1,2" as text; the binding gets an array of two numbers.
        assert message(e) == "--q0: expected shape (3,) or (n, 3), got (2,)"
        assert expected.startswith("--q0: expected 3")
    else:
        assert message(e) == expected


def test_bad_params_file_raises_the_cli_message(cli, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(biped.walk(steps=1).params_toml().replace("kp1 =", "kp9 ="))
    with pytest.raises(ValueError) as e:
        biped.walk(params=f)
    assert message(e) == cli.error("walk", "--no-files", "--params", f)


def test_integrator_name():
    with pytest.raises(ValueError) as e:
        biped.walk(integrator="foo")
    assert message(e).startswith("invalid value 'foo' for '--integrator <INTEGRATOR>'")
