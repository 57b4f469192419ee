"""biped.tune: the same search as `biped tune` (same seed, same result to the last bit), its
result replays with biped.walk, and bad input raises the tool's message."""

import numpy as np
import pytest

import biped
from conftest import message

SMALL = dict(starts=2, steps=3, max_evals=25, seed=3)
SMALL_ARGS = ["--starts", "2", "--steps", "3", "--max-evals", "25", "--seed", "3"]


def test_equals_cli(cli, tmp_path):
    t = biped.tune("velocity", 0.6, start="velocity-0.9", **SMALL)
    out = tmp_path / "t.toml"
    j = cli.json("tune", "--criterion", "velocity", "--target", "0.6", "--from", "velocity-0.9",
                 *SMALL_ARGS, "--out", out)
    assert t.achieved == j["achieved"]
    assert t.objective == j["objective"]
    assert t.start_objective == j["start_objective"]
    assert t.cot == j["cot"]
    assert t.evaluations == j["evaluations"]
    assert t.parameters == j["parameters"]
    assert t.params == j["params"]
    assert t.outcome == j["outcome"]
    assert t.start == j["from"]
    assert t.stages == j["stages"]
    assert t.fixed_point_residual == j["fixed_point_residual"]
    assert [r["objective"] for r in t.runs] == [r["objective"] for r in j["runs"]]
    assert t.params_toml() == out.read_text()


def test_fixed_point_replays_periodically():
    """Judged at the fixed point, the file starts at x* and every step repeats the gait."""
    t = biped.tune("velocity", 0.7, start="velocity-0.9", **SMALL)
    assert t.fixed_point_residual < 1e-8
    w = biped.walk(params=t)
    assert np.allclose(w.steps["x_plus"], w.steps["x_start"], atol=1e-6)
    assert w.steps["velocity"][-1] == pytest.approx(t.achieved, rel=1e-6)


def test_transient_equals_cli(cli, tmp_path):
    t = biped.tune("step-length", 0.3, start="step-length-0.4", transient=True, **SMALL)
    j = cli.json("tune", "--criterion", "step-length", "--target", "0.3", "--from", "step-length-0.4",
                 "--transient", *SMALL_ARGS, "--out", tmp_path / "t.toml")
    assert (t.achieved, t.objective, t.parameters) == (j["achieved"], j["objective"], j["parameters"])
    assert t.fixed_point_residual is None and not t.settings["fixed_point"]


def test_replays_and_threads(tmp_path):
    # Judged by the transient, the tune's walk is the replay itself.
    t = biped.tune("frequency", 2.5, start="frequency-3.7", threads=1, transient=True, **SMALL)
    t2 = biped.tune("frequency", 2.5, start="frequency-3.7", threads=2, transient=True, **SMALL)
    assert t.parameters == t2.parameters
    w = biped.walk(params=t)
    assert w.metrics["steady"]["frequency"] == t.achieved
    f = tmp_path / "tuned.toml"
    t.save(f)
    assert biped.walk(params=f).step_records == w.step_records


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--criterion", "velocity", "--target", "0"], dict(criterion="velocity", target=0.0)),
        (["--criterion", "velocity", "--target", "0.5", "--starts", "0"], dict(criterion="velocity", target=0.5, starts=0)),
        (["--criterion", "velocity", "--target", "0.5", "--steps", "100001"], dict(criterion="velocity", target=0.5, steps=100001)),
        (["--criterion", "velocity", "--target", "0.5", "--w1", "-1"], dict(criterion="velocity", target=0.5, w1=-1.0)),
        (["--criterion", "velocity", "--target", "0.5", "--from", "velocity-5"], dict(criterion="velocity", target=0.5, start="velocity-5")),
        (["--criterion", "velocity", "--target", "0.5", "--threads", "0"], dict(criterion="velocity", target=0.5, threads=0)),
        (["--criterion", "velocity", "--target", "0.5", "--rho-weight", "-2"], dict(criterion="velocity", target=0.5, rho_weight=-2.0)),
    ],
)
def test_bad_input_raises_the_cli_message(cli, tmp_path, args, kwargs):
    with pytest.raises(ValueError) as e:
        biped.tune(**kwargs)
    assert message(e) == cli.error("tune", *args, "--out", tmp_path / "x.toml")


def test_criterion_name():
    with pytest.raises(ValueError) as e:
        biped.tune("speed", 1.0)
    assert message(e).startswith("invalid value 'speed' for '--criterion <NAME>'")
