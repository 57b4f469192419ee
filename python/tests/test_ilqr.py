"""biped.ilqr_walk: equal to `biped ilqr-walk --json` to the last bit; the plan the one
`biped.ocp` solves and the torques eq 40 of it; bad input raises the tool's message."""

import numpy as np
import pytest

import biped
from conftest import ROOT, message
from test_walk import assert_same_walk


STANDARD = str(ROOT / "presets/standard-matched-0.88.toml")


def assert_same_ilqr(w, j):
    assert_same_walk(w, j)
    assert w.params == j["params"]
    assert w.row == j["row"] and w.params_file == j["params_file"]
    assert w.impact_policy == j["impact_policy"]
    assert w.impact_timing == j["impact_timing"]
    assert np.array_equal(w.cycle_residuals, j["cycle_residuals"])
    plan = dict(w.plan)
    assert plan.pop("solve_ms") > 0
    assert plan == {k: v for k, v in j["plan"].items() if k != "solve_ms"}
    counters = dict(w.ilqr)
    counters.pop("replan_seconds")
    assert counters == {k: v for k, v in j["ilqr"].items() if k != "replan_seconds"}


def test_default_equals_cli(cli):
    w = biped.ilqr_walk(steps=3)
    assert_same_ilqr(w, cli.json("ilqr-walk", "--no-files", "--steps", "3"))
    assert w.row == "vel-0.877-cycle" and w.impact_policy == "periodic"
    assert w.interpolation == "phase" and w.completed
    assert isinstance(w, biped.Walk)
    assert w.periodic_gains["sweeps"] > 0


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--row", "freq-1.7-cycle", "--steps", "2", "--impact", "hold", "--interpolation", "linear"],
         dict(row="freq-1.7-cycle", steps=2, impact="hold", interpolation="linear")),
        (["--row", "vel-0.877", "--steps", "2", "--impact", "replan"],
         dict(row="vel-0.877", steps=2, impact="replan")),
        (["--steps", "2", "--integrator", "rk4", "--dt", "0.0005", "--hip-force", "2"],
         dict(steps=2, integrator="rk4", dt=0.0005, hip_force=2.0)),
        (["--steps", "2", "--x-start", "-0.35,0.4,0.37,0.7,-1.6,5.7"],
         dict(steps=2, x_start=[-0.35, 0.4, 0.37, 0.7, -1.6, 5.7])),
    ],
)
def test_options_equal_cli(cli, args, kwargs):
    assert_same_ilqr(biped.ilqr_walk(**kwargs), cli.json("ilqr-walk", "--no-files", *args))


def test_params_file_equals_cli(cli, tmp_path):
    w = biped.ilqr_walk("freq-1.7-cycle", steps=2, impact="hold")
    f = tmp_path / "cycle.toml"
    f.write_text(w.params_toml())
    again = biped.ilqr_walk(params=f)
    assert again.step_records == w.step_records and again.params_file == "cycle"
    assert_same_ilqr(again, cli.json("ilqr-walk", "--no-files", "--params", f))


def test_plan_is_the_ocp_and_the_torque_eq_40():
    """With `hold`, the plan and gains are `biped.ocp`'s of the same row; the first torque is
    u*₀ (the state is the plan's x0); a replan walk keeps the first plan."""
    w = biped.ilqr_walk("vel-0.877", steps=1, impact="hold")
    o = biped.ocp("vel-0.877")
    assert np.array_equal(w.xs, o.xs) and np.array_equal(w.us, o.us)
    assert np.array_equal(w.plan_gains, o.gains) and np.array_equal(w.gains, o.gains)
    assert w.plan["cost"] == o.cost and w.periodic_gains is None
    x0 = np.array(w.params["q0"] + w.params["dq0"])
    assert np.array_equal(w.xs[0], x0)
    u = w.trajectory["u"][0]
    assert np.array_equal(u, np.clip(w.us[0], -30.0, 30.0))
    # The periodic gains are other gains along the same plan.
    p = biped.ilqr_walk("vel-0.877", steps=1)
    assert np.array_equal(p.xs, w.xs) and np.array_equal(p.plan_gains, w.plan_gains)
    assert p.gains.shape == w.gains.shape and not np.array_equal(p.gains, w.gains)
    r = biped.ilqr_walk("vel-0.877", steps=2, impact="replan")
    assert np.array_equal(r.xs, w.xs) and r.ilqr["replans"] == 2


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--steps", "0"], dict(steps=0)),
        (["--row", "vel-9"], dict(row="vel-9")),
        (["--dt", "0.001"], dict(dt=0.001)),
        (["--integrator", "euler", "--rtol", "1e-6"], dict(integrator="euler", rtol=1e-6)),
        (["--sample-dt", "-1"], dict(sample_dt=-1.0)),
        (["--hip-force", "inf"], dict(hip_force=float("inf"))),
        (["--hip-force-ramp", "-1"], dict(hip_force_ramp=-1.0)),
        (["--params", "/no/such/file.toml"], dict(params="/no/such/file.toml")),
        (["--params", STANDARD], dict(params=STANDARD)),
    ],
)
def test_bad_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.ilqr_walk(**kwargs)
    files = [] if args[0] == "--sample-dt" else ["--no-files"]
    assert message(e) == cli.error("ilqr-walk", *files, *args)


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--impact", "keep"], dict(impact="keep")),
        (["--interpolation", "cubic"], dict(interpolation="cubic")),
    ],
)
def test_bad_choice_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.ilqr_walk(**kwargs)
    assert message(e).startswith(cli.error("ilqr-walk", "--no-files", *args))


def test_x_start_shape():
    with pytest.raises(ValueError) as e:
        biped.ilqr_walk(x_start=[0.0] * 5)
    assert message(e) == "--x-start: expected shape (6,) or (n, 6), got (5,)"
