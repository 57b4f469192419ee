#!/usr/bin/env python3
"""q̈ = forward_dynamics(x, u) from Python, side by side in one run:

* ``biped.Model.forward_dynamics`` — one state per call, and a batch of n states per call;
* CasADi's Python ``Function`` call (NumPy arguments, and ``DM`` ones) of the same model derived in CasADi SX from the
  Lagrangian (``bench/casadi/generate.py``'s derivation: points of eqs 1–6, T, V, M and
  C q̇ + G, q̈ = ``ca.solve(M, B u − C q̇ − G)``), one call, and ``Function.map(n)`` batched;
* Pinocchio's ``aba`` on the same 3-DoF planar chain built as a kinematic tree of revolute-y
  joints with point masses (stance leg from the foot, swing leg and torso from the hip), whose
  relative angles θ = (q1, q2 − q1, q3 − q1) map to the report's absolute q;
* the native per-state cost of ``biped bench dynamics --json`` (the same function in Rust).

Every peer is first checked against biped on the benchmark states. Build the extension
with ``maturin develop --release`` (from python/), install the peers
(``pip install -r python/bench/requirements.txt``), build the tool
(``cargo build --release -p biped --no-default-features``), then run
``python python/bench/forward_dynamics.py [--json]``. Pinocchio's pip package is ``pin``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import timeit
from pathlib import Path

import numpy as np

import biped

ROOT = Path(__file__).resolve().parents[2]


def states(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = np.empty((n, 6))
    x[:, :3] = rng.uniform(-0.6, 0.6, (n, 3))
    x[:, 3:] = rng.uniform(-4.0, 4.0, (n, 3))
    return x, rng.uniform(-30.0, 30.0, (n, 2))


def per_call_ns(fn, number: int, repeat: int = 301) -> float:
    """Median over `repeat` short rounds (of `number` calls) of the mean time of one call (ns):
    on a shared machine a round that is preempted is an outlier, not the median."""
    return float(np.median(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e9)


def casadi_function(model: biped.Model):
    sys.path.insert(0, str(ROOT / "bench/casadi"))
    from generate import derive, load_model  # noqa: E402 (the project's CasADi derivation)

    fd, _ = derive(load_model(ROOT / "model" / f"{model.name}.toml"), cse=True)
    return fd


def pinocchio_aba(model: biped.Model):
    import pinocchio as pin

    (m1, m2, m3), (l1, l2, l3), g = model.masses, model.lengths, model.gravity_constant
    pm = pin.Model()
    pm.gravity = pin.Motion(np.array([0.0, 0.0, -g, 0.0, 0.0, 0.0]))

    def point(mass, z):
        return pin.Inertia(mass, np.array([0.0, 0.0, z]), np.zeros((3, 3)))

    eye = pin.SE3.Identity()
    hip = pin.SE3(np.eye(3), np.array([0.0, 0.0, l1]))
    stance = pm.addJoint(0, pin.JointModelRY(), eye, "stance")
    pm.appendBodyToJoint(stance, point(m1, 0.5 * l1), eye)
    swing = pm.addJoint(stance, pin.JointModelRY(), hip, "swing")
    pm.appendBodyToJoint(swing, point(m2, -0.5 * l2), eye)
    torso = pm.addJoint(stance, pin.JointModelRY(), hip, "torso")
    pm.appendBodyToJoint(torso, point(m3, 0.5 * l3), eye)
    data = pm.createData()
    # q = T θ (absolute from relative angles); generalized forces τ_θ = Tᵀ τ_q, τ_q = B u.
    T = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 1.0]])
    Tinv = np.linalg.inv(T)
    B = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    TtB = T.T @ B

    def fd(x, u):
        th, dth = Tinv @ x[:3], Tinv @ x[3:]
        return T @ pin.aba(pm, data, th, dth, TtB @ u)

    def raw(th, dth, tau):
        return pin.aba(pm, data, th, dth, tau)

    return fd, raw, (Tinv, TtB), pin.__version__


def native(model: str) -> dict | None:
    exe = Path(os.environ.get("BIPED", ROOT / "target/release/biped"))
    if not exe.exists():
        return None
    r = subprocess.run([str(exe), "bench", "dynamics", "--json"], capture_output=True, text=True)
    return json.loads(r.stdout) if r.returncode == 0 else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="three_link")
    ap.add_argument("--batch", type=int, default=100_000, help="the large batch's states")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    m = biped.Model(a.model)
    X, U = states(256)
    ref = m.forward_dynamics(X, U)
    r: dict = {"model": m.name, "python": sys.version.split()[0], "numpy": np.__version__}

    x, u = X[0].copy(), U[0].copy()
    r["biped_call_ns"] = per_call_ns(lambda: m.forward_dynamics(x, u), 500)
    r["biped_call_derivatives_ns"] = per_call_ns(lambda: m.forward_dynamics_derivatives(x, u), 500)

    try:
        import casadi as ca

        f = casadi_function(m)
        got = np.array([np.asarray(f(X[i], U[i])).ravel() for i in range(len(X))])
        r["casadi"] = ca.__version__
        r["casadi_max_abs_diff"] = float(np.abs(got - ref).max())
        r["casadi_call_ns"] = per_call_ns(lambda: f(x, u), 50)
        xd, ud = ca.DM(x), ca.DM(u)
        r["casadi_call_dm_ns"] = per_call_ns(lambda: f(xd, ud), 50)
        fm = f.map(a.batch)
        Xb, Ub = states(a.batch, seed=2)
        Xt, Ut = np.ascontiguousarray(Xb.T), np.ascontiguousarray(Ub.T)
        out = np.asarray(fm(Xt, Ut)).T
        r["casadi_map_max_abs_diff"] = float(np.abs(out - m.forward_dynamics(Xb, Ub)).max())
        r["casadi_map_ns_per_state"] = per_call_ns(lambda: fm(Xt, Ut), 1, repeat=11) / a.batch
    except ImportError as e:
        r["casadi"] = f"not installed ({e})"

    try:
        fd, raw, (Tinv, TtB), version = pinocchio_aba(m)
        got = np.array([fd(X[i], U[i]) for i in range(len(X))])
        r["pinocchio"] = version
        r["pinocchio_max_abs_diff"] = float(np.abs(got - ref).max())
        th, dth, tau = Tinv @ x[:3], Tinv @ x[3:], TtB @ u
        r["pinocchio_aba_call_ns"] = per_call_ns(lambda: raw(th, dth, tau), 500)
        r["pinocchio_aba_with_coordinates_ns"] = per_call_ns(lambda: fd(x, u), 200)
    except ImportError as e:
        r["pinocchio"] = f"not installed ({e})"

    # Batches: 1024 states (the native benchmark's count, in cache) and a large one.
    for n in (1024, a.batch):
        Xb, Ub = states(n, seed=2)
        rounds = 2001 if n <= 4096 else 31
        r[f"biped_batch{n}_ns_per_state"] = per_call_ns(lambda: m.forward_dynamics(Xb, Ub), 1, rounds) / n
        r[f"biped_batch{n}_derivatives_ns_per_state"] = (
            per_call_ns(lambda: m.forward_dynamics_derivatives(Xb, Ub), 1, rounds) / n
        )
    nat = native(m.name)
    if nat is not None:
        r["native_forward_dynamics_ns"] = nat["forward_dynamics_ns"]
        r["native_forward_dynamics_jacobian_ns"] = nat["forward_dynamics_jacobian_ns"]
        r["batch1024_over_native"] = r["biped_batch1024_ns_per_state"] / nat["forward_dynamics_ns"]
        r["batch1024_derivatives_over_native"] = (
            r["biped_batch1024_derivatives_ns_per_state"] / nat["forward_dynamics_jacobian_ns"]
        )
    if a.json:
        print(json.dumps(r, indent=2))
        return
    w = max(map(len, r))
    for k, v in r.items():
        print(f"{k:<{w}}  {v:.4g}" if isinstance(v, float) else f"{k:<{w}}  {v}")


if __name__ == "__main__":
    main()
