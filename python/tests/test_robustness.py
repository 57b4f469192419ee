"""biped.robustness: its keywords are the fields of the application layer's robustness request
(the parity test); a limit it reports is where the walk of the same controller and plant stops
completing; the suite has one row per controller, gait and estimator it names; bad input
raises a ValueError naming the keyword and the rule."""

import inspect

import pytest

import biped
from conftest import message

SMALL = dict(steps=4, seeds=1, iterations=3)


def test_keywords_are_the_requests_fields():
    fields = biped.request_fields("robustness")
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(biped.robustness).parameters) == set(fields)


def test_the_hip_force_limit_is_where_the_walk_stops_completing():
    r = biped.robustness(ilqr="vel-0.877-cycle", **SMALL)
    (pair,) = r["pairs"]
    assert pair["ilqr"]["name"] == "vel-0.877-cycle" and pair["standard"]["name"] == "matched-0.88"
    # The unperturbed walk is the iLQR walk on the default plant.
    walk = biped.ilqr_walk("vel-0.877-cycle", steps=4, sample_dt=None)
    assert pair["ilqr"]["velocity"] == pytest.approx(walk.metrics["steady"]["velocity"], rel=1e-12)
    forward = pair["ilqr"]["limits"]["hip_force_n"][1]
    resolution = r["max_force"] / 2 ** r["bisection_iterations"]
    assert forward < r["max_force"], "the gait survives every force tried"
    assert biped.ilqr_walk("vel-0.877-cycle", steps=4, hip_force=forward, sample_dt=None).completed
    beyond = biped.ilqr_walk("vel-0.877-cycle", steps=4, hip_force=forward + resolution, sample_dt=None)
    assert not beyond.completed


def test_the_suite_has_a_row_per_controller_gait_and_estimator():
    r = biped.robustness(controllers="standard,ilqr-hold", gaits=["0.88"], estimator="both", **SMALL)
    rows = [(x["gait"], x["controller"], x["estimator"]) for x in r["results"]]
    assert rows == [
        ("0.88", "standard", "none"),
        ("0.88", "standard", "ekf"),
        ("0.88", "ilqr-hold", "none"),
        ("0.88", "ilqr-hold", "ekf"),
    ]
    # Behind the filter the plant is the filter's ticked semi-implicit Euler.
    plants = {x["estimator"]: x["plant"] for x in r["results"]}
    assert plants["ekf"].startswith("semi-implicit") and plants["none"].startswith("dopri")
    assert all(x["mismatch"]["plant"] == "heavy_torso" for x in r["results"])


# A keyword, the rule it breaks, and the words of the message that state the rule.
BAD = [
    (dict(steps=0), "steps", "must be a whole number >= 1, got 0"),
    (dict(steps=10001), "steps", "from 1 to 10000, got 10001"),
    (dict(seeds=1001), "seeds", "from 1 to 1000, got 1001"),
    (dict(iterations=61), "iterations", "from 1 to 60, got 61"),
    (dict(ilqr="nope"), "ilqr", "unknown row `nope`"),
    (dict(standard="nope"), "standard", "`nope` is not a file, a Table 1 row"),
    (dict(ilqr="missing.toml"), "ilqr", "cannot read parameters file missing.toml"),
    (dict(impact="bounce"), "impact", "periodic, hold, replan"),
    (dict(gaits="0.8"), "gaits/controllers", "a setting of the suite"),
    (dict(controllers="standard", ilqr="vel-0.877"), "ilqr/controllers", "a setting of the matched pairs"),
    (dict(controllers="lqr"), "controllers", "`lqr` is not a controller"),
    (dict(controllers=5), "controllers", "must be a string of names"),
    (dict(controllers="mpc", gaits="0.5"), "gaits", "`0.5` is not a gait of the suite (0.88, 0.8)"),
    (dict(controllers="mpc", estimator="kalman"), "estimator", "`kalman` is not one of none, ekf, both"),
    (dict(controllers="mpc", mismatch="four_link"), "mismatch", "`four_link` is not a generated model"),
    (dict(controllers="scheduled", gaits="0.88"), "controllers", "add it to gaits"),
]


@pytest.mark.parametrize("kwargs,keyword,rule", BAD, ids=[b[1] + ":" + b[2][:24] for b in BAD])
def test_bad_input_names_the_keyword(kwargs, keyword, rule):
    with pytest.raises(ValueError) as e:
        biped.robustness(**kwargs)
    m = message(e)
    assert m.startswith(keyword + ":") and rule in m, m
