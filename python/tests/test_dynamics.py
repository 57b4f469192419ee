"""biped.eval, biped.impact and biped.integrators: the requests of `biped eval`, `biped impact`
and `biped integrators`, tested by their physics (eq 18, the impact's energies, the sweep, the
integrators' energy) and their bad input named by the keyword."""

import inspect

import numpy as np
import pytest

import biped
from conftest import message

Q, DQ, U = [0.1, -0.2, 0.3], [1.0, 0.5, -0.2], [1.5, -2.0]


@pytest.mark.parametrize("name", ["eval", "impact", "integrators"])
def test_keywords_are_the_requests_fields(name):
    fields = biped.request_fields(name)
    assert len(fields) == len(set(fields))
    assert set(inspect.signature(getattr(biped, name)).parameters) == set(fields)


@pytest.mark.parametrize("model", biped.MODELS)
def test_eval_satisfies_eq_18(model):
    e = biped.eval(Q, DQ, u=U, model=model)
    assert e["model"] == model
    # M q̈ + C q̇ + G = B u, and T = ½ q̇ᵀ M q̇, at the same state.
    lhs = e["M"] @ e["ddq"] + e["C"] @ np.array(DQ) + e["G"]
    assert np.allclose(lhs, e["B"] @ np.array(U), atol=1e-9)
    assert e["kinetic"] == pytest.approx(0.5 * np.array(DQ) @ e["M"] @ np.array(DQ), rel=1e-12)
    # The model's points: the hip and the swing foot of the same angles.
    pts = biped.Model(model).points(Q)
    names = biped.Model.point_names
    assert np.array_equal(e["r_hip"], pts[names.index("hip")])
    assert np.array_equal(e["r_swf"], pts[names.index("swing_foot")])


def test_eval_without_torques_is_the_unactuated_motion():
    e = biped.eval(Q, DQ)
    m = biped.Model()
    assert np.array_equal(e["ddq"], m.forward_dynamics(Q + DQ))


def test_the_reports_impact_loses_its_kinetic_energy_and_keeps_the_potential():
    i = biped.impact()
    # The report's case, q⁻ = (π/6, −π/6, π/10), q̇⁻ = (1, 0.2, 0): its 27.92 % (§2.3 question 2).
    assert i["ke_loss_percent"] == pytest.approx(27.92, abs=0.005)
    assert i["ke_after"] < i["ke_before"]
    assert i["pe_after"] == pytest.approx(i["pe_before"], abs=1e-9)
    # The legs swap; the velocities are the map's.
    q = [np.pi / 6, -np.pi / 6, np.pi / 10]
    assert np.allclose(i["q_plus"], [q[1], q[0], q[2]])
    x_plus = biped.Model().impact(q + [1.0, 0.2, 0.0])
    assert np.array_equal(i["dq_plus"], x_plus[3:])
    # Angular momentum about the impact point is conserved: A₊ q̇⁺ = A₋ q̇⁻ (eq 27).
    assert np.allclose(i["A_plus"] @ i["dq_plus"], i["A_minus"] @ np.array([1.0, 0.2, 0.0]))


def test_the_sweep_loses_more_with_longer_steps():
    s = biped.impact(sweep=True)
    assert s["alpha"].shape == s["step_length"].shape == s["ke_loss_percent"].shape == (181,)
    assert s["alpha"][0] == 0.0 and s["alpha"][-1] == pytest.approx(np.pi / 4)
    # Up to Table 1's longest step, 0.4 m, the loss grows with the step.
    upto = s["step_length"] <= 0.4
    assert np.all(np.diff(s["ke_loss_percent"][upto]) >= 0)
    # Each point is the impact map at its state.
    k = np.argmin(np.abs(s["alpha"] - np.pi / 6))
    single = biped.impact([s["alpha"][k], -s["alpha"][k], 0.0], [1.0, 0.2, 0.0])
    assert single["ke_loss_percent"] == s["ke_loss_percent"][k]


def test_integrators_the_symplectic_method_keeps_the_energy():
    r = biped.integrators()
    assert r["svg_files"] == []
    rows = {(row["method"], row["dt"]): row for row in r["rows"]}
    for dt in {row["dt"] for row in r["rows"]}:
        explicit, semi = rows[("ExplicitEuler", dt)], rows[("SemiImplicitEuler", dt)]
        # Explicit Euler spirals outwards; semi-implicit Euler's energy error is smaller.
        assert explicit["energy_drift"] > 0
        assert abs(semi["energy_drift"]) < explicit["energy_drift"]
    # The smaller step, the smaller error, for every fixed-step method (dopri's is its tolerance's).
    for method in {m for m, _ in rows}:
        errs = sorted((dt, row["mse"]) for (m, dt), row in rows.items() if m == method)
        if method != "Dopri5":
            assert errs[0][1] < errs[-1][1], method


BAD = [
    (biped.eval, dict(q=[1.0, 2.0], dq=DQ), "q", "expected shape (3,)"),
    (biped.eval, dict(q=Q, dq=[0.0, np.nan, 0.0]), "dq", "value 2 is not finite"),
    (biped.eval, dict(q=Q, dq=DQ, u=[np.inf, 0.0]), "u", "value 1 is not finite"),
    (biped.eval, dict(q=Q, dq=DQ, model="nope"), "model", "`nope` is neither a generated model"),
    (biped.impact, dict(q=[0.0, 0.0]), "q", "expected shape (3,)"),
    (biped.impact, dict(dq=[0.0, 0.0, np.inf]), "dq", "value 3 is not finite"),
    (biped.impact, dict(q=Q, sweep=True), "sweep/q", "give one of them"),
    (biped.impact, dict(dq=DQ, sweep=True), "sweep/dq", "give one of them"),
    (biped.impact, dict(model="nope"), "model", "`nope` is neither a generated model"),
]


@pytest.mark.parametrize("fn, kwargs, keyword, rule", BAD, ids=[f"{f.__name__}-{k}-{i}" for i, (f, _, k, _) in enumerate(BAD)])
def test_bad_input_names_the_keyword(fn, kwargs, keyword, rule):
    with pytest.raises(ValueError) as e:
        fn(**kwargs)
    m = message(e)
    assert m.startswith(f"{keyword}: "), m
    assert rule in m, m
    assert "--" not in m, m
