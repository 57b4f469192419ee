"""biped.mpc_walk: equal to `biped mpc-walk --json` to the last bit (one iteration per tick,
so the time budget cannot cut one); the torque held over each tick; bad input raises the
tool's message."""

import numpy as np
import pytest

import biped
from conftest import message
from test_walk import assert_same_walk


def assert_same_mpc(w, j):
    assert_same_walk(w, j)
    assert w.params == j["params"]
    assert w.row == j["row"] and w.params_file == j["params_file"]
    assert w.mpc == j["mpc"]
    assert w.noise == j["noise"] and w.estimator == j["estimator"]
    assert w.impact_timing == j["impact_timing"]
    assert np.array_equal(w.cycle_residuals, j["cycle_residuals"])
    plan = {k: v for k, v in w.plan.items() if k != "solve_ms"}
    assert plan == {k: v for k, v in j["plan"].items() if k != "solve_ms"}
    # Solve times are wall time; the counts are not.
    for k in ("ticks", "iterations_mean"):
        assert w.ticks[k] == j["ticks"][k], k
    assert 0 < w.ticks["tick_ms_p50"] <= w.ticks["tick_ms_max"]


def test_equals_cli(cli):
    # Without a trajectory, as the tool without files (a sample can fall in a tick the plant
    # has not reached, and that tick's solve counts).
    w = biped.mpc_walk(steps=2, rate=250, sample_dt=None)
    assert_same_mpc(w, cli.json("mpc-walk", "--no-files", "--quiet", "--steps", "2", "--rate", "250"))
    assert w.completed and w.row == "vel-0.877-cycle" and isinstance(w, biped.Walk)
    assert w.mpc["settings"]["horizon"] == w.params["horizon"] + 0.03
    assert w.ticks["iterations_mean"] == 1.0 and w.noise is None


def test_iterations_within_an_unbounded_budget_equal_cli(cli):
    """Two iterations per tick: deterministic when the budget cannot cut them."""
    kw = dict(steps=2, rate=500, iterations=2, time_budget=1e9, horizon=0.2, params=None)
    args = ["--steps", "2", "--rate", "500", "--iterations", "2", "--time-budget", "1e9",
            "--horizon", "0.2"]
    w = biped.mpc_walk(sample_dt=None, **kw)
    assert_same_mpc(w, cli.json("mpc-walk", "--no-files", "--quiet", *args))
    assert w.ticks["iterations_mean"] > 1.0 and w.mpc["horizon_nodes"] == 200


def test_noise_and_ekf_equal_cli(cli, tmp_path):
    args = ["--steps", "2", "--rate", "250", "--noise-q", "0.01,0.015,0.01",
            "--noise-dq", "0.3,0.2,0.12", "--noise-seed", "3", "--estimator", "ekf",
            "--index", "phase", "--substeps", "4", "--sample-dt", "0.004"]
    w = biped.mpc_walk(steps=2, rate=250, noise_q=[0.01, 0.015, 0.01], noise_dq=(0.3, 0.2, 0.12),
                       noise_seed=3, estimator="ekf", index="phase", substeps=4, sample_dt=0.004)
    # With the trajectory sampled as the tool samples the one it writes.
    j = cli.json("mpc-walk", "--out", tmp_path, "--quiet", *args)
    assert_same_mpc(w, j)
    assert w.stats["samples"] == j["stats"]["samples"]
    assert w.noise["seed"] == 3 and w.estimator["kind"] == "ekf"
    assert w.mpc["plant_dt"] == pytest.approx(0.004 / 4, rel=1e-15)


def test_torque_is_held_over_each_tick():
    """The plant is semi-implicit Euler stepping inside each 4 ms tick: every sample of a tick
    has the tick's torque, and a tick's solve counts once."""
    rate = 250
    w = biped.mpc_walk(steps=2, rate=rate, sample_dt=0.0008)
    tr = w.trajectory
    keep = ~tr["pre_impact"]
    tick = np.floor(tr["t_step"][keep] * rate + 1e-6).astype(int)
    held = {}
    for step, k, u in zip(tr["step"][keep], tick, tr["u"][keep]):
        first = held.setdefault((int(step), int(k)), u)
        assert np.array_equal(u, first), (step, k)
    assert len(held) > 100
    assert len(held) <= w.ticks["ticks"] <= len(held) + 2 * len(w.steps["step"])
    assert np.all(np.abs(tr["u"]) <= 30.0)


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--steps", "0"], dict(steps=0)),
        (["--row", "vel-9"], dict(row="vel-9")),
        (["--rate", "300"], dict(rate=300.0)),
        (["--horizon", "-1"], dict(horizon=-1.0)),
        (["--horizon", "100"], dict(horizon=100.0)),
        (["--time-budget", "0"], dict(time_budget=0.0)),
        (["--iterations", "0"], dict(iterations=0)),
        (["--iterations", "101"], dict(iterations=101)),
        (["--substeps", "0"], dict(substeps=0)),
        (["--noise-seed", "-1"], dict(noise_seed=-1)),
        (["--noise-q", "-0.1,0.1,0.1"], dict(noise_q=[-0.1, 0.1, 0.1])),
        (["--params", "/no/such/file.toml"], dict(params="/no/such/file.toml")),
    ],
)
def test_bad_input_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.mpc_walk(**kwargs)
    assert message(e) == cli.error("mpc-walk", "--no-files", "--quiet", *args)


@pytest.mark.parametrize(
    "args, kwargs",
    [(["--estimator", "kalman"], dict(estimator="kalman")), (["--index", "q1"], dict(index="q1"))],
)
def test_bad_choice_raises_the_cli_message(cli, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.mpc_walk(**kwargs)
    assert message(e).startswith(cli.error("mpc-walk", "--no-files", *args))
