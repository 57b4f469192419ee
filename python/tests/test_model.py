"""biped.Model: equal to `biped eval`/`biped impact` to the last bit, batched equal to looped,
and consistent with physics (finite differences, closed forms)."""

import numpy as np
import pytest

import biped
from conftest import ROOT, message

STATES = [
    (0.1, -0.2, 0.3, 1.0, 0.5, -0.2),
    (-0.371, 0.382, 0.129, 0.607, -1.162, 3.857),
    (0.5235987755982988, -0.5235987755982988, 0.3141592653589793, 1.0, 0.2, 0.0),
    (-1e-3, 2.5, -3.0, -7.0, 12.0, 0.25),
]
CONTROLS = [(0.0, 0.0), (1.0, 2.0), (-30.0, 17.5), (3.25, -0.125)]


def csv(v):
    return ",".join(repr(float(x)) for x in v)


def random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    x = np.empty((n, 6))
    x[:, :3] = rng.uniform(-1.2, 1.2, (n, 3))
    x[:, 3:] = rng.uniform(-5.0, 5.0, (n, 3))
    u = rng.uniform(-30.0, 30.0, (n, 2))
    return x, u


@pytest.mark.parametrize("name", biped.MODELS)
@pytest.mark.parametrize("k", range(len(STATES)))
def test_equals_eval(cli, name, k):
    x, u = np.array(STATES[k]), np.array(CONTROLS[k])
    j = cli.json("eval", "--q", csv(x[:3]), "--dq", csv(x[3:]), "--u", csv(u), "--model", name)
    m = biped.Model(name)
    q, dq = x[:3], x[3:]
    assert j["model"] == m.name
    assert np.array_equal(m.mass_matrix(q), np.array(j["M"]))
    assert np.array_equal(m.coriolis(q, dq), np.array(j["C"]))
    assert np.array_equal(m.gravity(q), np.array(j["G"]))
    assert np.array_equal(m.forward_dynamics(x, u), np.array(j["ddq"]))
    assert m.kinetic_energy(q, dq) == j["kinetic"]
    assert m.potential_energy(q) == j["potential"]
    pts = m.points(q)
    names = biped.Model.point_names
    assert np.array_equal(pts[names.index("swing_foot")], np.array(j["r_swf"]))
    assert np.array_equal(pts[names.index("hip")], np.array(j["r_hip"]))


@pytest.mark.parametrize("name", biped.MODELS)
def test_impact_equals_cli(cli, name):
    for x in STATES:
        x = np.array(x)
        j = cli.json("impact", "--q", csv(x[:3]), "--dq", csv(x[3:]), "--model", name)
        xp = biped.Model(name).impact(x)
        assert np.array_equal(xp[:3], np.array(j["q_plus"]))
        assert np.array_equal(xp[3:], np.array(j["dq_plus"]))


@pytest.mark.parametrize("name", biped.MODELS)
def test_batched_equals_looped(name):
    m = biped.Model(name)
    x, u = random_states(257)
    q, dq = x[:, :3], x[:, 3:]
    ddq, ddq_dx, ddq_du = m.forward_dynamics_derivatives(x, u)
    one = [m.forward_dynamics_derivatives(x[i], u[i]) for i in range(len(x))]
    assert np.array_equal(ddq, np.stack([o[0] for o in one]))
    assert np.array_equal(ddq_dx, np.stack([o[1] for o in one]))
    assert np.array_equal(ddq_du, np.stack([o[2] for o in one]))
    pairs = [
        (m.mass_matrix(q), [m.mass_matrix(r) for r in q]),
        (m.coriolis(q, dq), [m.coriolis(a, b) for a, b in zip(q, dq)]),
        (m.gravity(q), [m.gravity(r) for r in q]),
        (m.forward_dynamics(x, u), [m.forward_dynamics(a, b) for a, b in zip(x, u)]),
        (m.impact(x), [m.impact(r) for r in x]),
        (m.points(q), [m.points(r) for r in q]),
        (m.kinetic_energy(q, dq), [m.kinetic_energy(a, b) for a, b in zip(q, dq)]),
        (m.potential_energy(q), [m.potential_energy(r) for r in q]),
    ]
    for batched, looped in pairs:
        assert np.array_equal(batched, np.array(looped))
    # One control row for every state; lists, non-contiguous and float32 inputs.
    assert np.array_equal(m.forward_dynamics(x, u[0]), np.stack([m.forward_dynamics(r, u[0]) for r in x]))
    assert np.array_equal(m.forward_dynamics(np.asfortranarray(x), u), m.forward_dynamics(x, u))
    assert np.array_equal(m.gravity(list(q[0])), m.gravity(q[0]))
    assert m.forward_dynamics(np.empty((0, 6))).shape == (0, 3)


def test_shapes():
    m = biped.Model()
    x, u = random_states(5)
    assert m.name == "three_link"
    assert m.mass_matrix(x[0, :3]).shape == (3, 3)
    assert m.mass_matrix(x[:, :3]).shape == (5, 3, 3)
    assert m.points(x[:, :3]).shape == (5, 6, 2)
    assert [a.shape for a in m.forward_dynamics_derivatives(x[0], u[0])] == [(3,), (3, 6), (3, 2)]
    assert isinstance(m.kinetic_energy(x[0, :3], x[0, 3:]), float)
    assert m.kinetic_energy(x[:, :3], x[:, 3:]).shape == (5,)
    assert np.array_equal(m.forward_dynamics(x[0]), m.forward_dynamics(x[0], [0.0, 0.0]))


def test_bad_input_raises():
    m = biped.Model()
    with pytest.raises(ValueError) as e:
        m.forward_dynamics(np.zeros(5))
    assert message(e) == "x: expected shape (6,) or (n, 6), got (5,)"
    with pytest.raises(ValueError) as e:
        m.forward_dynamics(np.zeros((4, 6)), np.zeros((3, 2)))
    assert message(e) == "u: 3 rows, but x has 4; give the same number of rows or a single row"
    with pytest.raises(ValueError) as e:
        m.coriolis(np.zeros((2, 2, 3)), np.zeros(3))
    assert message(e) == "q: expected shape (3,) or (n, 3), got (2, 2, 3)"
    with pytest.raises(ValueError):
        m.gravity("abc")


def test_unknown_model_message(cli):
    with pytest.raises(ValueError) as e:
        biped.Model("no_such_model")
    assert message(e) == cli.error("eval", "--q", "0,0,0", "--dq", "0,0,0", "--model", "no_such_model")


def test_model_file_resolves(cli, tmp_path):
    """A model file resolves to the generated model of its numbers, as `--model FILE` does."""
    assert biped.Model(str(ROOT / "model/heavy_torso.toml")).name == "heavy_torso"
    other = tmp_path / "other.toml"
    other.write_text((ROOT / "model/three_link.toml").read_text().replace("torso = 17.0", "torso = 18.0"))
    with pytest.raises(ValueError) as e:
        biped.Model(str(other))
    assert message(e) == cli.error("eval", "--q", "0,0,0", "--dq", "0,0,0", "--model", other)


@pytest.mark.parametrize("name", biped.MODELS)
def test_derivatives_against_finite_differences(name):
    m = biped.Model(name)
    x, u = random_states(20, seed=3)
    ddq, dx, du = m.forward_dynamics_derivatives(x, u)
    h = 1e-6
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd = (m.forward_dynamics(x + e, u) - m.forward_dynamics(x - e, u)) / (2 * h)
        assert np.allclose(dx[:, :, j], fd, rtol=1e-6, atol=1e-5)
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        fd = (m.forward_dynamics(x, u + e) - m.forward_dynamics(x, u - e)) / (2 * h)
        assert np.allclose(du[:, :, j], fd, rtol=1e-6, atol=1e-6)
    assert np.array_equal(ddq, m.forward_dynamics(x, u))


@pytest.mark.parametrize("name", biped.MODELS)
def test_physics(name):
    """M q̈ + C q̇ + G = B u (eq 18), T = ½ q̇ᵀ M q̇, G = ∂V/∂q, Ṁ − 2C skew-symmetric."""
    m = biped.Model(name)
    x, u = random_states(50, seed=7)
    q, dq = x[:, :3], x[:, 3:]
    M, C, G = m.mass_matrix(q), m.coriolis(q, dq), m.gravity(q)
    B = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    ddq = m.forward_dynamics(x, u)
    lhs = np.einsum("nij,nj->ni", M, ddq) + np.einsum("nij,nj->ni", C, dq) + G
    assert np.allclose(lhs, u @ B.T, atol=1e-9)
    assert np.allclose(m.kinetic_energy(q, dq), 0.5 * np.einsum("ni,nij,nj->n", dq, M, dq), rtol=1e-12)
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        dV = (m.potential_energy(q + e) - m.potential_energy(q - e)) / (2 * h)
        assert np.allclose(G[:, j], dV, rtol=1e-6, atol=1e-6)
        dM = (m.mass_matrix(q + e) - m.mass_matrix(q - e)) / (2 * h)
        if j == 0:
            Mdot = dM * dq[:, 0, None, None]
        else:
            Mdot += dM * dq[:, j, None, None]
    S = Mdot - 2 * C
    assert np.allclose(S, -np.transpose(S, (0, 2, 1)), atol=1e-6)
    # Impact: the relabelling, and the kinetic energy does not grow.
    xp = m.impact(x)
    assert np.array_equal(xp[:, :3], q[:, [1, 0, 2]])
    assert np.all(m.kinetic_energy(xp[:, :3], xp[:, 3:]) <= m.kinetic_energy(q, dq) * (1 + 1e-12))


def test_report_impact_loss():
    """The report's §2.3 impact: 27.92 % of the kinetic energy lost."""
    m = biped.Model("three_link")
    x = np.array(STATES[2])
    xp = m.impact(x)
    before, after = m.kinetic_energy(x[:3], x[3:]), m.kinetic_energy(xp[:3], xp[3:])
    assert round(100 * (before - after) / before, 2) == 27.92


def stamps_in_middle(call):
    """Runs `call` in a thread and counts this thread's loop iterations in the middle half of
    the call: none when the call holds the GIL (this thread runs only for a switch interval,
    5 ms, before the call starts and after it returns), many when it is released."""
    import threading
    import time

    span = []

    def work():
        span.append(time.perf_counter())
        call()
        span.append(time.perf_counter())

    t = threading.Thread(target=work)
    t.start()
    stamps = []
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    s = np.array(stamps)
    a, b = span
    return int(((s > a + 0.25 * (b - a)) & (s < b - 0.25 * (b - a))).sum())


def test_batch_releases_the_gil():
    import ctypes

    # The control: a C call that holds the GIL (ctypes.PyDLL keeps it) lets this thread run
    # only before the call starts.
    assert stamps_in_middle(lambda: ctypes.PyDLL(None).usleep(100_000)) == 0
    m = biped.Model()
    x = np.tile(np.array(STATES[1]), (1_000_000, 1))
    assert stamps_in_middle(lambda: m.forward_dynamics(x)) > 100
