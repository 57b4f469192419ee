"""biped.transition: equal to `biped transition --json` (without its wall time); bad input
raises the tool's message."""

import pytest

import biped
from conftest import message


def test_one_candidate_equals_cli(cli):
    args = dict(alpha=[0.4], step_length=[0.15], horizon=[0.5], steps=5)
    r = biped.transition(-30.0, **args)
    j = cli.json(
        "transition", "--hip-force", "-30", "--alpha", "0.4", "--step-length", "0.15",
        "--horizon", "0.5", "--steps", "5",
    )
    del j["seconds"]
    assert r == j
    assert r["gait"] == "ilqr-robust-0.8-force-30" and r["then"] == "ilqr"
    (c,) = r["results"]
    assert c["plan_walks"] and c["steps_walked"] == 5
    assert len(c["x_plus"]) == 6


def test_a_named_gait_from_a_start_state_equals_cli(cli):
    x = [-0.2183, 0.2970, 1.0116, 1.6265, 0.7045, 1.6171]
    r = biped.transition(
        -51.0, gait="ilqr-robust-0.8-force-51", x_start=x, alpha=[1.0], step_length=[0.25],
        horizon=[0.35], steps=3, then="mpc",
    )
    j = cli.json(
        "transition", "--hip-force", "-51", "--gait", "ilqr-robust-0.8-force-51",
        "--x-start=" + ",".join(map(str, x)), "--alpha", "1.0", "--step-length", "0.25",
        "--horizon", "0.35", "--steps", "3", "--then", "mpc",
    )
    del j["seconds"]
    assert r == j
    assert r["then"] == "mpc" and r["start"] == x


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(horizon=[3.0]), ["--horizon", "3"]),
        (dict(alpha=[]), None),
        (dict(gait="fast"), ["--gait", "fast"]),
        (dict(clearance=-0.02), ["--clearance", "-0.02"]),
        (dict(then="pd"), ["--then", "pd"]),
        (dict(iterations=0), ["--iterations", "0"]),
    ],
)
def test_bad_input_raises_the_tools_message(cli, kwargs, flags):
    with pytest.raises(ValueError) as e:
        biped.transition(**kwargs)
    if flags is None:
        assert message(e).startswith("--alpha: needs at least one value")
    else:
        assert message(e).startswith(cli.error("transition", *flags))
