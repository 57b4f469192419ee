#!/usr/bin/env python3
"""The 30-step walk of Table 1's "Velocity 0.9" row, simulated as the report did it: scipy solve_ivp.

This is the peer of the project's walking-speed goal (README, "Speed"): "30 steps of Table 1's
Velocity 0.9 row | scipy solve_ivp RK45, rtol 1e-8 | 2.45–3.05 s, 0.888 m/s". It is independent
of the Rust code: it reads the same model file (model/three_link.toml) and derives everything
again from the report's equations (§2.1–2.6), with one of two right-hand sides (`--rhs`):

- `numpy` (the default, class `Biped`): the closed form below, written out by hand in numpy;
- `lambdify` (class `LambdifiedBiped`), the report's way: SymPy 1.14 derives the same model from
  its Lagrangian (the points of eqs 1–12 as expressions of q1, q2, q3 with the parameters of the
  model file, velocities by Jacobians, T and V, M = ∂²T/∂q̇², C from the Christoffel symbols
  C_kj = Σᵢ ½ (∂M_kj/∂qᵢ + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇ᵢ, G = ∂V/∂q, A± as the Jacobians in q̇ of
  the angular momenta of eqs 22–27), nothing simplified, and `sympy.lambdify` turns M, C, G,
  T, x_swf, z_swf and A± into numpy functions; the right-hand side is the same as the numpy
  one's, M, C, G called and `np.linalg.solve`d at every evaluation ("symbolic
  derivation of M, C, G, A± | SymPy 1.14 (derivation + lambdify) | 0.34–0.38 s").
  `check_lambdify` verifies its M, C, G and impact map against the numpy ones (to 1e-12).

The numpy model:

- points of eqs 1–12. Every point r of the model has the form x = Σₖ aₖ sin qₖ, z = Σₖ aₖ cos qₖ
  with constant coefficients a (r1: (l1/2, 0, 0), r2: (l1, −l2/2, 0), r3: (l1, 0, l3/2),
  hip: (l1, 0, 0), swing foot: (l1, −l2, 0)), so its Jacobian (eq 13) is
  J = [[aₖ cos qₖ], [−aₖ sin qₖ]] and J̇ q̇ = Σₖ aₖ (−sin qₖ, −cos qₖ) q̇ₖ²;
- T = Σ ½ mᵢ |Jᵢ q̇|², V = Σ mᵢ g zᵢ (eqs 14–16); eq 17 for point masses is
  Σ mᵢ Jᵢᵀ(Jᵢ q̈ + J̇ᵢ q̇) + ∂V/∂q = τ, which in the form of eq 18 gives, with the constant
  P = Σ mᵢ aᵢ aᵢᵀ and s = Σ mᵢ aᵢ,
      M_jk = P_jk cos(q_j − q_k),  C_jk = P_jk sin(q_j − q_k) q̇_k,  G_j = −g s_j sin q_j;
  `check_model` verifies M, C q̇ and G against central-difference Jacobians of the points;
- the impact map of eqs 19–28: q⁺ = (q2, q1, q3); A₋ from the angular momenta of the whole robot
  about the swing foot (eq 22), of the stance leg about the hip (eq 23) and of the torso about the
  hip (eq 24); A₊ from the whole robot about the new stance foot (eq 25), of the new swing leg
  (the same physical leg, mass m1 as in eq 26) and of the torso about the hip (eq 27);
  q̇⁺ = A₊⁻¹ A₋ q̇⁻. It reproduces the report's 27.92 % kinetic-energy loss (§2.3.1);
- the standard controller (eqs 29–34): y1 = q3 − α, y2 = −q2 − q1,
  u1 = k1P y1 + k1D ẏ1, u2 = k2P y2 + k2D ẏ2, saturated at ±30 N·m, τ = B u with
  B = [[1, 0], [0, 1], [−1, −1]];
- each step `solve_ivp(rhs, (t0, t0 + 2), x, method="RK45", rtol=1e-8, atol=...)` with the
  terminal event z_swf + 0.01 = 0, direction −1 , then the impact map,
  30 times. The time runs on across steps; the stance foot advances by x_swf at each impact.

Commands (the numbers go to stdout, progress to stderr):

  walk.py walk  [--rhs numpy|lambdify] [--atol 1e-6] [--repeats 3] [--json] [--compare BIPED]
      one configuration: wall time (median of the repeats), per-step impact times and states,
      steady velocity; with --compare, the same walk by `BIPED walk --row velocity-0.9 --steps 30
      --atol ATOL --json --no-files` and the largest differences.
  walk.py bench --biped BIPED [--rounds 5]
      in one run: the SymPy derivation (timed once, cold), the model checks, both right-hand
      sides timed alone, one untimed warm-up walk, then for --rounds rounds (the order reversed
      every round) the numpy peer at atol 1e-6 and 1e-10, the lambdify peer at atol 1e-6 and
      `BIPED bench walk --json`; the cross-checks against `BIPED walk` and between the two peers
      (impact times), and one JSON object with the medians (over the rounds) and their ratios
      (bench/scipy/run.sh runs this). `speedup` is against the numpy peer, `speedup_vs_lambdify`
      against the lambdify one, both at atol 1e-6 on both sides.
      Wall times are the figures; the CPU times of the scipy process are given beside them,
      because on a loaded machine the two differ by up to 2×.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import scipy
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[2]

# Table 1, "Velocity 0.9" row (report §2.6.2).
ROW = {
    "name": "velocity-0.9",
    "q0": (-0.371, 0.382, 0.129),
    "dq0": (0.607, -1.162, 3.857),
    # (k1P, k2P, k1D, k2D, alpha)
    "gains": (352.0, 179.0, 80.0, 4.65, 0.194),
}
STEPS = 30
RTOL = 1e-8
SCIPY_DEFAULT_ATOL = 1e-6
TIGHT_ATOL = 1e-10  # `biped walk`'s default
GROUND = -0.01  # event z_swf − GROUND = 0, direction −1
STEP_TIMEOUT = 2.0  # s
U_MAX = 30.0  # N·m
STEADY_WINDOW = 10
B = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])


def load_model(path: Path) -> dict:
    with path.open("rb") as f:
        m = tomllib.load(f)
    return {
        "name": path.stem,
        "masses": [float(m["masses"][k]) for k in ("stance_leg", "swing_leg", "torso")],
        "lengths": [float(m["lengths"][k]) for k in ("stance_leg", "swing_leg", "torso")],
        "gravity": float(m["gravity"]),
    }


class Biped:
    """Kinematics (eqs 1–13), dynamics (eqs 14–18) and impact map (eqs 19–28) of the model."""

    def __init__(self, model: dict):
        m1, m2, m3 = model["masses"]
        l1, l2, l3 = model["lengths"]
        self.m = np.array([m1, m2, m3])
        self.l = np.array([l1, l2, l3])
        self.g = model["gravity"]
        # x = a · sin q, z = a · cos q for every point (eqs 1–12).
        self.a = {
            "r1": np.array([0.5 * l1, 0.0, 0.0]),
            "r2": np.array([l1, -0.5 * l2, 0.0]),
            "r3": np.array([l1, 0.0, 0.5 * l3]),
            "h": np.array([l1, 0.0, 0.0]),
            "swf": np.array([l1, -l2, 0.0]),
            "t": np.array([l1, 0.0, l3]),
        }
        masses = self.a["r1"], self.a["r2"], self.a["r3"]
        self.P = sum(mi * np.outer(ai, ai) for mi, ai in zip(self.m, masses))
        self.s = sum(mi * ai for mi, ai in zip(self.m, masses))

    # --- kinematics -------------------------------------------------------------------------
    def point(self, name: str, q) -> np.ndarray:
        a = self.a[name]
        return np.array([a @ np.sin(q), a @ np.cos(q)])

    def jacobian(self, name: str, q) -> np.ndarray:
        a = self.a[name]
        return np.array([a * np.cos(q), -a * np.sin(q)])

    def z_swf(self, q) -> float:
        l1, l2, _ = self.l
        return l1 * math.cos(q[0]) - l2 * math.cos(q[1])

    def x_swf(self, q) -> float:
        l1, l2, _ = self.l
        return l1 * math.sin(q[0]) - l2 * math.sin(q[1])

    # --- dynamics, eq 18 --------------------------------------------------------------------
    def M(self, q) -> np.ndarray:
        return self.P * np.cos(q[:, None] - q[None, :])

    def C(self, q, dq) -> np.ndarray:
        return self.P * np.sin(q[:, None] - q[None, :]) * dq[None, :]

    def G(self, q) -> np.ndarray:
        return -self.g * self.s * np.sin(q)

    def kinetic_energy(self, q, dq) -> float:
        return 0.5 * dq @ self.M(q) @ dq

    # --- impact map, eqs 19–28 --------------------------------------------------------------
    def _momentum_row(self, q, about: np.ndarray, points) -> np.ndarray:
        """Row A such that Σ mᵢ (rᵢ − about) × ṙᵢ = A q̇ (planar cross product x·vz − z·vx)."""
        row = np.zeros(3)
        for name, mi in points:
            d = self.point(name, q) - about
            J = self.jacobian(name, q)
            row += mi * (d[0] * J[1] - d[1] * J[0])
        return row

    def impact(self, q_minus, dq_minus):
        m1, m2, m3 = self.m
        qm = np.asarray(q_minus, dtype=float)
        qp = qm[[1, 0, 2]]  # eqs 19–21
        swf, hip_m, hip_p = self.point("swf", qm), self.point("h", qm), self.point("h", qp)
        A_minus = np.array([
            self._momentum_row(qm, swf, [("r1", m1), ("r2", m2), ("r3", m3)]),  # eq 22
            self._momentum_row(qm, hip_m, [("r1", m1)]),  # eq 23
            self._momentum_row(qm, hip_m, [("r3", m3)]),  # eq 24
        ])
        A_plus = np.array([
            self._momentum_row(qp, np.zeros(2), [("r1", m1), ("r2", m2), ("r3", m3)]),  # eq 25
            self._momentum_row(qp, hip_p, [("r2", m1)]),  # eq 26
            self._momentum_row(qp, hip_p, [("r3", m3)]),  # eq 27
        ])
        dqp = np.linalg.solve(A_plus, A_minus @ np.asarray(dq_minus, dtype=float))  # eq 28
        return qp, dqp


class LambdifiedBiped:
    """The same model the report's way (§2.1–2.3): derived from the Lagrangian with SymPy and
    turned into numpy functions by `sympy.lambdify`, none of it simplified or hand-optimised.
    Same interface as `Biped` for `swing_phase` and `walk`."""

    def __init__(self, model: dict):
        t = time.perf_counter()
        import sympy as sp
        self.import_s = time.perf_counter() - t
        t = time.perf_counter()
        m1, m2, m3 = model["masses"]
        l1, l2, l3 = model["lengths"]
        g = model["gravity"]
        q = q1, q2, q3 = sp.symbols("q1:4")
        dq = sp.symbols("dq1:4")
        sin, cos = sp.sin, sp.cos
        r = {  # eqs 1–12
            "r1": sp.Matrix([l1 / 2 * sin(q1), l1 / 2 * cos(q1)]),
            "r2": sp.Matrix([l1 * sin(q1) - l2 / 2 * sin(q2), l1 * cos(q1) - l2 / 2 * cos(q2)]),
            "r3": sp.Matrix([l1 * sin(q1) + l3 / 2 * sin(q3), l1 * cos(q1) + l3 / 2 * cos(q3)]),
            "h": sp.Matrix([l1 * sin(q1), l1 * cos(q1)]),
            "swf": sp.Matrix([l1 * sin(q1) - l2 * sin(q2), l1 * cos(q1) - l2 * cos(q2)]),
            "t": sp.Matrix([l1 * sin(q1) + l3 * sin(q3), l1 * cos(q1) + l3 * cos(q3)]),
        }
        v = {k: p.jacobian(q) * sp.Matrix(dq) for k, p in r.items()}  # eq 13
        masses = [("r1", m1), ("r2", m2), ("r3", m3)]
        T = sum(m / 2 * v[k].dot(v[k]) for k, m in masses)  # eq 14
        V = sum(m * g * r[k][1] for k, m in masses)  # eq 15
        M = sp.hessian(T, dq)  # eq 18
        C = sp.Matrix(3, 3, lambda k, j: sum(  # Christoffel symbols of the first kind
            (M[k, j].diff(q[i]) + M[k, i].diff(q[j]) - M[i, j].diff(q[k])) / 2 * dq[i]
            for i in range(3)))
        G = sp.derive_by_array(V, q)

        def H(about, points):  # planar angular momentum Σ mᵢ (rᵢ − about) × ṙᵢ
            return sum(m * ((r[k][0] - about[0]) * v[k][1] - (r[k][1] - about[1]) * v[k][0])
                       for k, m in points)

        # eqs 22–27; A₊ is evaluated at q⁺
        A_minus = sp.Matrix([H(r["swf"], masses), H(r["h"], [("r1", m1)]),
                             H(r["h"], [("r3", m3)])]).jacobian(dq)
        A_plus = sp.Matrix([H((0, 0), masses), H(r["h"], [("r2", m1)]),
                            H(r["h"], [("r3", m3)])]).jacobian(dq)
        self.M = sp.lambdify([q], M, "numpy")
        self.C = sp.lambdify([q, dq], C, "numpy")
        self.G = sp.lambdify([q], G, "numpy")
        self.kinetic_energy = sp.lambdify([q, dq], T, "numpy")
        self.x_swf = sp.lambdify([q], r["swf"][0], "numpy")
        self.z_swf = sp.lambdify([q], r["swf"][1], "numpy")
        self.A_minus = sp.lambdify([q], A_minus, "numpy")
        self.A_plus = sp.lambdify([q], A_plus, "numpy")
        self.derivation_s = time.perf_counter() - t  # derivation + lambdify

    def impact(self, q_minus, dq_minus):
        qm = np.asarray(q_minus, dtype=float)
        qp = qm[[1, 0, 2]]  # eqs 19–21
        dqp = np.linalg.solve(self.A_plus(qp), self.A_minus(qm) @ np.asarray(dq_minus))  # eq 28
        return qp, dqp


LAMBDIFY_TOL = 1e-12


def check_lambdify(lb: LambdifiedBiped, b: Biped, seed: int = 2) -> dict:
    """The lambdified M, C, G and impact map against the numpy closed form at random states,
    relative to 1 + the largest entry."""
    rng = np.random.default_rng(seed)
    dyn, imp = 0.0, 0.0
    for _ in range(10):
        q = rng.uniform(-1.0, 1.0, 3)
        dq = rng.uniform(-3.0, 3.0, 3)
        for f, g in ((lb.M(q), b.M(q)), (lb.C(q, dq), b.C(q, dq)), (lb.G(q), b.G(q))):
            dyn = max(dyn, np.abs(f - g).max() / (1.0 + np.abs(g).max()))
        (_, f), (_, g) = lb.impact(q, dq), b.impact(q, dq)
        imp = max(imp, np.abs(f - g).max() / (1.0 + np.abs(g).max()))
    return {"max_relative_error_M_C_G_vs_numpy": dyn, "max_relative_error_impact_vs_numpy": imp,
            "derivation_s": lb.derivation_s, "sympy_import_s": lb.import_s}


def check_model(b: Biped, seed: int = 1) -> dict:
    """M, C q̇ and G against central differences of the points (eqs 1–6 written out), and the
    report's impact answer (§2.3.1: 27.92 % of the kinetic energy lost)."""
    l1, l2, l3 = b.l
    pts = [
        lambda q: np.array([0.5 * l1 * math.sin(q[0]), 0.5 * l1 * math.cos(q[0])]),
        lambda q: np.array([l1 * math.sin(q[0]) - 0.5 * l2 * math.sin(q[1]),
                            l1 * math.cos(q[0]) - 0.5 * l2 * math.cos(q[1])]),
        lambda q: np.array([l1 * math.sin(q[0]) + 0.5 * l3 * math.sin(q[2]),
                            l1 * math.cos(q[0]) + 0.5 * l3 * math.cos(q[2])]),
    ]
    h = 1e-5

    def num_jac(f, q):
        return np.column_stack([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(3)])

    rng = np.random.default_rng(seed)
    err = 0.0
    for _ in range(20):
        q = rng.uniform(-1.0, 1.0, 3)
        dq = rng.uniform(-3.0, 3.0, 3)
        Js = [num_jac(f, q) for f in pts]
        M = sum(mi * J.T @ J for mi, J in zip(b.m, Js))
        # J̇ q̇ = d/dε J(q + ε q̇) q̇ at ε = 0
        dJdq = [(num_jac(f, q + h * dq) - num_jac(f, q - h * dq)) / (2 * h) @ dq for f in pts]
        Cdq = sum(mi * J.T @ a for mi, J, a in zip(b.m, Js, dJdq))
        G = sum(mi * b.g * J[1] for mi, J in zip(b.m, Js))
        scale = 1.0 + np.abs(M).max() + np.abs(Cdq).max() + np.abs(G).max()
        err = max(err, np.abs(M - b.M(q)).max() / scale,
                  np.abs(Cdq - b.C(q, dq) @ dq).max() / scale,
                  np.abs(G - b.G(q)).max() / scale)
    qm = np.array([math.pi / 6, -math.pi / 6, math.pi / 10])
    dqm = np.array([1.0, 0.2, 0.0])
    qp, dqp = b.impact(qm, dqm)
    loss = 1.0 - b.kinetic_energy(qp, dqp) / b.kinetic_energy(qm, dqm)
    return {"max_relative_error_vs_finite_differences": err, "impact_ke_loss_percent": 100 * loss}


def swing_phase(b: Biped):
    """The right-hand side ẋ = (q̇, M⁻¹(B u − C q̇ − G)) under the standard controller, and the
    touchdown event z_swf + 0.01 = 0 crossed downwards."""
    k1p, k2p, k1d, k2d, alpha = ROW["gains"]
    M, C, G, z_swf = b.M, b.C, b.G, b.z_swf

    def rhs(t, x):
        q, dq = x[:3], x[3:]
        # standard controller, eqs 29–34, saturated
        u = np.array([k1p * (q[2] - alpha) + k1d * dq[2],
                      k2p * (-q[1] - q[0]) + k2d * (-dq[1] - dq[0])])
        u = np.clip(u, -U_MAX, U_MAX)
        ddq = np.linalg.solve(M(q), B @ u - C(q, dq) @ dq - G(q))
        return np.concatenate((dq, ddq))

    def touchdown(t, x):
        return z_swf(x[:3]) - GROUND

    touchdown.terminal = True
    touchdown.direction = -1
    return rhs, touchdown


def walk(b: Biped, atol: float, rtol: float = RTOL, steps: int = STEPS) -> dict:
    """The hybrid walk: `steps` swing phases by solve_ivp RK45, each ended by the impact event."""
    rhs, touchdown = swing_phase(b)
    x = np.array(ROW["q0"] + ROW["dq0"], dtype=float)
    t0, r0 = 0.0, 0.0
    records, nfev, n_steps, outcome = [], 0, 0, "completed"
    for k in range(1, steps + 1):
        sol = solve_ivp(rhs, (t0, t0 + STEP_TIMEOUT), x, method="RK45", rtol=rtol, atol=atol,
                        events=touchdown)
        nfev += sol.nfev
        n_steps += len(sol.t) - 1
        if sol.status != 1:
            outcome = f"step {k}: no impact within {STEP_TIMEOUT} s ({sol.message})"
            break
        te = float(sol.t_events[0][0])
        xm = sol.y_events[0][0]
        length = b.x_swf(xm[:3])
        qp, dqp = b.impact(xm[:3], xm[3:])
        records.append({
            "step": k, "t_start": t0, "t_impact": te, "duration": te - t0, "length": length,
            "velocity": length / (te - t0), "r0": r0, "x_minus": xm.tolist(),
            "x_plus": qp.tolist() + dqp.tolist(),
            "ke_loss": 1.0 - b.kinetic_energy(qp, dqp) / b.kinetic_energy(xm[:3], xm[3:]),
        })
        if length <= 0:
            outcome = f"step {k}: backward (step length {length:.4f} m)"
            break
        t0, r0, x = te, r0 + length, np.concatenate((qp, dqp))
    last = records[-STEADY_WINDOW:]
    return {
        "outcome": outcome,
        "steps_walked": len(records),
        "steady_velocity": statistics.fmean(r["velocity"] for r in last) if last else math.nan,
        "steady_step_length": statistics.fmean(r["length"] for r in last) if last else math.nan,
        "steady_step_time": statistics.fmean(r["duration"] for r in last) if last else math.nan,
        "simulated_time_s": t0,
        "distance_m": r0,
        "nfev": nfev,
        "integrator_steps": n_steps,
        "steps": records,
    }


def timed_walk(b: Biped, atol: float) -> tuple[float, float, dict]:
    """Wall time (s), CPU time of this process (s) and the walk."""
    t, c = time.perf_counter(), time.process_time()
    w = walk(b, atol)
    return time.perf_counter() - t, time.process_time() - c, w


def rhs_us(b: Biped, n: int = 20000) -> tuple[float, float]:
    """µs per call of the right-hand side alone (the rest of a walk's time is solve_ivp's):
    wall and CPU time, the fastest of 3 rounds of n calls."""
    rhs, _ = swing_phase(b)
    x = np.array(ROW["q0"] + ROW["dq0"], dtype=float)
    wall, cpu = math.inf, math.inf
    for _ in range(3):
        t, c = time.perf_counter(), time.process_time()
        for _ in range(n):
            rhs(0.0, x)
        wall = min(wall, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return wall / n * 1e6, cpu / n * 1e6


def run_json(cmd: list[str]) -> dict:
    p = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(p.stdout)


def biped_walk(biped: str, atol: float) -> dict:
    return run_json([biped, "walk", "--row", ROW["name"], "--steps", str(STEPS),
                     "--rtol", repr(RTOL), "--atol", repr(atol), "--json", "--no-files"])


def compare(ours: dict, theirs: dict) -> dict:
    """Largest differences between the scipy walk and `biped walk --json`'s."""
    steps = theirs["steps"]
    n = min(len(ours["steps"]), len(steps))
    dt = [abs(s["t_impact"] - (o["t_start"] + o["duration"])) for s, o in zip(ours["steps"], steps)]
    dxp = [max(abs(a - c) for a, c in zip(s["x_plus"], o["x_plus"]))
           for s, o in zip(ours["steps"], steps)]
    dl = [abs(s["length"] - o["length"]) for s, o in zip(ours["steps"], steps)]
    return {
        "steps_compared": n,
        "steps_scipy": len(ours["steps"]),
        "steps_ours": len(steps),
        "max_impact_time_diff_s": max(dt) if dt else math.nan,
        "max_post_impact_state_diff": max(dxp) if dxp else math.nan,
        "max_step_length_diff_m": max(dl) if dl else math.nan,
        "steady_velocity_scipy": ours["steady_velocity"],
        "steady_velocity_ours": theirs["steady"]["velocity"],
        "steady_velocity_diff": abs(ours["steady_velocity"] - theirs["steady"]["velocity"]),
    }


def peer_diff(a: dict, b: dict) -> dict:
    """Largest differences between two scipy walks (the two right-hand sides)."""
    pairs = list(zip(a["steps"], b["steps"]))
    return {
        "steps": [len(a["steps"]), len(b["steps"])],
        "max_impact_time_diff_s": max(abs(x["t_impact"] - y["t_impact"]) for x, y in pairs),
        "max_post_impact_state_diff": max(max(abs(u - w) for u, w in zip(x["x_plus"], y["x_plus"]))
                                          for x, y in pairs),
        "nfev": [a["nfev"], b["nfev"]],
    }


def versions() -> dict:
    v = {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__}
    if "sympy" in sys.modules:
        v["sympy"] = sys.modules["sympy"].__version__
    return v


def log(*a):
    print("walk.py:", *a, file=sys.stderr, flush=True)


def cmd_walk(a) -> int:
    model = load_model(a.model)
    nb = Biped(model)
    b = nb if a.rhs == "numpy" else LambdifiedBiped(model)
    mc = check_model(nb)
    if b is not nb:
        mc["lambdify"] = check_lambdify(b, nb)
    times, cpu, w = [], [], None
    for _ in range(a.repeats):
        s, c, w = timed_walk(b, a.atol)
        times.append(s)
        cpu.append(c)
    out = {
        "row": ROW["name"], "steps": STEPS, "rhs": a.rhs, "method": "RK45", "rtol": RTOL,
        "atol": a.atol,
        "wall_s": statistics.median(times), "wall_s_min": min(times), "wall_s_all": times,
        "cpu_s": statistics.median(cpu),
        "versions": versions(), "model_check": mc,
        **{k: v for k, v in w.items()},
    }
    if a.compare:
        out["compare"] = compare(w, biped_walk(a.compare, a.atol))
    if a.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{ROW['name']}, {STEPS} steps, solve_ivp RK45 rtol {RTOL:g} atol {a.atol:g}, "
          f"rhs {a.rhs} "
          f"(scipy {scipy.__version__}, numpy {np.__version__}): outcome {w['outcome']}")
    print(f"{'step':>4} {'t_impact':>10} {'T (s)':>8} {'L (m)':>8} {'v (m/s)':>8}  x_plus")
    for r in w["steps"]:
        xp = " ".join(f"{v:+.6f}" for v in r["x_plus"])
        print(f"{r['step']:>4} {r['t_impact']:>10.6f} {r['duration']:>8.5f} {r['length']:>8.5f} "
              f"{r['velocity']:>8.5f}  {xp}")
    print(f"steady velocity (last {STEADY_WINDOW} steps) {w['steady_velocity']:.6f} m/s; "
          f"{w['nfev']} rhs evaluations, {w['integrator_steps']} steps; wall time median "
          f"{out['wall_s']:.3f} s (min {out['wall_s_min']:.3f} s) of {a.repeats}")
    print(f"model check: M, Cq̇, G vs finite differences {mc['max_relative_error_vs_finite_differences']:.1e}; "
          f"report impact answer {mc['impact_ke_loss_percent']:.2f} % KE lost")
    if "lambdify" in mc:
        lc = mc["lambdify"]
        print(f"lambdify: derivation + lambdify {lc['derivation_s']:.3f} s "
              f"(import {lc['sympy_import_s']:.3f} s); "
              f"vs numpy: M, C, G {lc['max_relative_error_M_C_G_vs_numpy']:.1e}, "
              f"impact {lc['max_relative_error_impact_vs_numpy']:.1e}")
    if a.compare:
        c = out["compare"]
        print(f"vs {a.compare} walk --atol {a.atol:g}: max |Δt_impact| {c['max_impact_time_diff_s']:.2e} s, "
              f"max |Δx⁺| {c['max_post_impact_state_diff']:.2e}, steady velocity "
              f"{c['steady_velocity_ours']:.6f} (Δ {c['steady_velocity_diff']:.2e})")
    return 0


def cmd_bench(a) -> int:
    model = load_model(a.model)
    load_before = os.getloadavg()
    b = Biped(model)
    lb = LambdifiedBiped(model)
    mc = check_model(b)
    lc = check_lambdify(lb, b)
    dyn, imp = lc["max_relative_error_M_C_G_vs_numpy"], lc["max_relative_error_impact_vs_numpy"]
    log(f"model check: {mc['max_relative_error_vs_finite_differences']:.1e} vs finite differences, "
        f"impact KE loss {mc['impact_ke_loss_percent']:.2f} % (report: 27.92 %); lambdify: "
        f"derivation {lb.derivation_s:.3f} s, vs numpy {dyn:.1e} (M, C, G), {imp:.1e} (impact)")
    if max(dyn, imp) > LAMBDIFY_TOL:
        log(f"the lambdified model disagrees with the numpy one by more than {LAMBDIFY_TOL:g}")
        return 1
    us, us_l = rhs_us(b), rhs_us(lb, n=2000)
    timed_walk(b, SCIPY_DEFAULT_ATOL)  # warm-up, untimed
    s6, s10, sl, c6, c10, cl, ours = [], [], [], [], [], [], []
    w6 = w10 = wl = None
    for r in range(a.rounds):
        # Reverse the order every round, so that no side always runs first.
        order = ("numpy", "lambdify", "ours") if r % 2 == 0 else ("ours", "lambdify", "numpy")
        for who in order:
            if who == "numpy":
                t, c, w6 = timed_walk(b, SCIPY_DEFAULT_ATOL)
                s6.append(t)
                c6.append(c)
                t, c, w10 = timed_walk(b, TIGHT_ATOL)
                s10.append(t)
                c10.append(c)
            elif who == "lambdify":
                t, c, wl = timed_walk(lb, SCIPY_DEFAULT_ATOL)
                sl.append(t)
                cl.append(c)
            else:
                cmd = [a.biped, "bench", "walk", "--json"] + (["--rounds", str(a.biped_rounds)]
                                                              if a.biped_rounds else [])
                ours.append(run_json(cmd))
        log(f"round {r + 1}/{a.rounds}: scipy numpy {s6[-1]:.3f} s (atol 1e-6), "
            f"{s10[-1]:.3f} s (atol 1e-10); lambdify {sl[-1]:.3f} s (atol 1e-6); "
            f"ours {ours[-1]['walk_30_steps_ms']:.4f} ms, {ours[-1]['walk_30_steps_ms_default_atol']:.4f} ms")
    for w in (w6, w10, wl):
        if w["outcome"] != "completed":
            log(f"a scipy walk did not complete: {w['outcome']}")
            return 1
    ours6 = biped_walk(a.biped, SCIPY_DEFAULT_ATOL)
    cross10 = compare(w10, biped_walk(a.biped, TIGHT_ATOL))
    cross6 = compare(w6, ours6)
    cross_l = compare(wl, ours6)
    peers = peer_diff(wl, w6)
    log(f"lambdify vs numpy peer (atol 1e-6): max |Δt_impact| {peers['max_impact_time_diff_s']:.1e} s, "
        f"max |Δx⁺| {peers['max_post_impact_state_diff']:.1e}"
        + ("" if peers["max_impact_time_diff_s"] <= 1e-9 else "  (more than 1e-9 s!)"))
    ms6 = statistics.median(o["walk_30_steps_ms"] for o in ours)
    ms10 = statistics.median(o["walk_30_steps_ms_default_atol"] for o in ours)
    sc6, sc10, scl = statistics.median(s6), statistics.median(s10), statistics.median(sl)
    out = {
        "scipy_walk_30_steps_s": sc6,
        "scipy_walk_30_steps_s_atol_1e-10": sc10,
        "scipy_lambdify_walk_30_steps_s": scl,
        "walk_30_steps_ms": ms6,
        "walk_30_steps_ms_default_atol": ms10,
        "speedup": sc6 / (ms6 * 1e-3),
        "speedup_atol_1e-10": sc10 / (ms10 * 1e-3),
        "speedup_vs_lambdify": scl / (ms6 * 1e-3),
        "lambdify_vs_numpy_walk_time_ratio": scl / sc6,
        "lambdify_derivation_s": lb.derivation_s,
        "sympy_import_s": lb.import_s,
        "steady_velocity_scipy": w6["steady_velocity"],
        "steady_velocity_scipy_lambdify": wl["steady_velocity"],
        "steady_velocity_ours": statistics.median(o["steady_velocity"] for o in ours),
        "max_impact_time_diff_s": cross10["max_impact_time_diff_s"],
        "max_impact_time_diff_s_atol_1e-6": cross6["max_impact_time_diff_s"],
        "max_impact_time_diff_s_lambdify_vs_numpy": peers["max_impact_time_diff_s"],
        "steady_velocity_scipy_atol_1e-10": w10["steady_velocity"],
        "cross_check_atol_1e-10": cross10,
        "cross_check_atol_1e-6": cross6,
        "cross_check_lambdify_atol_1e-6": cross_l,
        "lambdify_vs_numpy_atol_1e-6": peers,
        "rounds": a.rounds,
        "scipy_walk_30_steps_s_all": s6,
        "scipy_walk_30_steps_s_atol_1e-10_all": s10,
        "scipy_lambdify_walk_30_steps_s_all": sl,
        "walk_30_steps_ms_all": [o["walk_30_steps_ms"] for o in ours],
        "walk_30_steps_ms_default_atol_all": [o["walk_30_steps_ms_default_atol"] for o in ours],
        "forward_dynamics_ns_all": [o.get("forward_dynamics_ns") for o in ours],
        "scipy_nfev": w6["nfev"],
        "scipy_nfev_atol_1e-10": w10["nfev"],
        "scipy_lambdify_nfev": wl["nfev"],
        "scipy_integrator_steps": w6["integrator_steps"],
        "scipy_integrator_steps_atol_1e-10": w10["integrator_steps"],
        "scipy_lambdify_integrator_steps": wl["integrator_steps"],
        "rhs_evaluations_ours": ours[-1].get("rhs_evaluations"),
        "rhs_evaluations_ours_default_atol": ours[-1].get("rhs_evaluations_default_atol"),
        "scipy_us_per_rhs_evaluation": sc6 * 1e6 / w6["nfev"],
        "scipy_lambdify_us_per_rhs_evaluation": scl * 1e6 / wl["nfev"],
        "scipy_rhs_alone_us": us[0],
        "scipy_rhs_alone_cpu_us": us[1],
        "scipy_lambdify_rhs_alone_us": us_l[0],
        "scipy_lambdify_rhs_alone_cpu_us": us_l[1],
        "scipy_walk_30_steps_cpu_s": statistics.median(c6),
        "scipy_walk_30_steps_cpu_s_atol_1e-10": statistics.median(c10),
        "scipy_lambdify_walk_30_steps_cpu_s": statistics.median(cl),
        "model_check": mc,
        "model_check_lambdify": lc,
        "rtol": RTOL,
        "versions": versions(),
        "biped": a.biped,
        "load_average_before": list(load_before),
        "load_average_after": list(os.getloadavg()),
        "cpus": os.cpu_count(),
    }
    print(json.dumps(out, indent=2))
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=ROOT / "model" / "three_link.toml")
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("walk", help="one configuration, with the per-step table")
    w.add_argument("--atol", type=float, default=SCIPY_DEFAULT_ATOL)
    w.add_argument("--rhs", choices=("numpy", "lambdify"), default="numpy",
                   help="numpy closed form or the report's SymPy lambdify (default: %(default)s)")
    w.add_argument("--repeats", type=int, default=3, help="timed walks; the median is reported")
    w.add_argument("--json", action="store_true")
    w.add_argument("--compare", metavar="BIPED", help="cross-check against `BIPED walk`")
    bn = sub.add_parser("bench", help="both scipy peers and `biped bench walk` alternating, "
                                      "one JSON object")
    bn.add_argument("--biped", required=True)
    bn.add_argument("--rounds", type=int, default=5, help="alternations (default: %(default)s)")
    bn.add_argument("--biped-rounds", type=int, default=None,
                    help="--rounds of each `biped bench walk` (default: its own)")
    a = ap.parse_args()
    if getattr(a, "repeats", 1) < 1 or getattr(a, "rounds", 1) < 1:
        ap.error("--repeats and --rounds must be at least 1")
    return cmd_walk(a) if a.cmd == "walk" else cmd_bench(a)


if __name__ == "__main__":
    sys.exit(main())
