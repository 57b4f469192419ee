"""biped.continue_branch: the request of `biped continue` (`continue` is a Python keyword),
tested by what the family does (the hip-force fold of velocity-0.9) and its bad input named
by the keyword."""

import inspect

import pytest

import biped
from conftest import message


def test_keywords_are_the_requests_fields():
    fields = biped.request_fields("continue_branch")
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(biped.continue_branch).parameters) == set(fields)


def test_the_hip_force_family_folds_where_the_stable_branch_turns_back():
    """velocity-0.9 pushed forwards: the stable gaits end at a fold near +3.73 N, where a
    multiplier crosses +1 and the branch turns back unstable."""
    c = biped.continue_branch(parameter="hip_force", range=(0.0, 5.0))
    assert c["gait"] == "velocity-0.9" and c["parameter"] == "hip_force" and c["start"] == 0.0
    assert c["down"] is None, "the gait is the range's lower end"
    up = c["up"]
    assert [e["kind"] for e in up["events"]] == ["fold"]
    lo, hi = up["events"][0]["bracket"]
    assert hi - lo <= 1e-6 and 3.70 < lo < 3.76
    # The fold's largest multiplier is +1, real.
    m = up["events"][0]["point"]["multipliers"][0]
    assert m["re"] == pytest.approx(1.0, abs=5e-3) and abs(m["im"]) < 1e-9
    rho = [p["spectral_radius"] for p in up["points"]]
    assert rho[0] < 1.0 < rho[-1]
    # The same family from the string form of the range, the first step halved: the same fold.
    c2 = biped.continue_branch("velocity-0.9", parameter="hip_force", range="0:5", step=0.01)
    lo2, _ = c2["up"]["events"][0]["bracket"]
    assert lo2 == pytest.approx(lo, abs=1e-5)


BAD = [
    (dict(range=(0.0, 1.0)), "parameter", "is required: one of kp1, kp2, kd1, kd2, alpha, hip_force"),
    (dict(parameter="kp9", range=(0.0, 1.0)), "parameter", "`kp9` is not a parameter"),
    (dict(parameter="hip_force"), "range", "is required"),
    (dict(parameter="hip_force", range="5:-5"), "range", "A < B"),
    (dict(parameter="hip_force", range=(5.0, -5.0)), "range", "A < B"),
    (dict(parameter="hip_force", range=[1.0]), "range", "expected \"A:B\" or two numbers"),
    (dict(parameter="hip_force", range=(1.0, 2.0)), "range", "hip_force = 0"),
    (dict(parameter="hip_force", range=(-1.0, 1.0), step=0.0), "step", "from 1e-4 to 0.5"),
    (dict(row="velocity-9", parameter="hip_force", range=(-1.0, 1.0)), "row", "unknown row `velocity-9`"),
    (dict(row="velocity-0.9", params="p.toml", parameter="hip_force", range=(-1.0, 1.0)), "row/params", "give one of them"),
    (dict(params="/no/such/file.toml", parameter="hip_force", range=(-1.0, 1.0)), "params", "/no/such/file.toml"),
]


@pytest.mark.parametrize("kwargs, keyword, rule", BAD, ids=[f"{k}-{i}" for i, (_, k, _) in enumerate(BAD)])
def test_bad_input_names_the_keyword(kwargs, keyword, rule):
    with pytest.raises(ValueError) as e:
        biped.continue_branch(**kwargs)
    m = message(e)
    assert m.startswith(f"{keyword}: "), m
    assert rule in m, m
    assert "--" not in m, m
