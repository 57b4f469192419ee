#!/usr/bin/env python3
"""The three-link biped derived independently in CasADi, emitted as C with CasADi's code generator.

This is the peer of the project's speed goal (README, "Speed"): "the same model through CasADi
3.8.2 code generation, C, gcc -O3 -march=native". It reads the same model file as our generator,
but derives everything again from the report (§2.1–2.2) in CasADi SX symbolics:

- points r1, r2, r3 of eqs 1–6 (the stance foot is the origin, angles absolute from the vertical);
- T = Σ ½ mᵢ |ṙᵢ|² (eq 14, ṙᵢ = ∂rᵢ/∂q · q̇, eq 13), V = Σ mᵢ g zᵢ (eq 15), L = T − V (eq 16);
- eq 17 in the form of eq 18: M = ∂²L/∂q̇², C q̇ + G = (∂/∂q ∂L/∂q̇) q̇ − ∂L/∂q (jacobian, jtimes);
- q̈ = M⁻¹ (B u − C q̇ − G) with the actuation matrix B, by ca.solve(M, rhs) (symbolic);
- ∂q̈/∂x and ∂q̈/∂u by ca.jacobian, x = (q, q̇), u = (u1, u2).

It writes target/casadi/biped_casadi.c and .h with two functions,
    fd(x[6], u[2]) -> ddq[3]
    fd_jac(x[6], u[2]) -> ddq[3], J_x[3x6], J_u[3x2]     (dense, column-major)
and, unless --no-compile, builds target/casadi/libbiped_casadi.so with
    gcc -O3 -march=native -shared -fPIC.
Everything is written only when its content changes, so running it again is cheap.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import casadi as ca

ROOT = Path(__file__).resolve().parents[2]


def load_model(path: Path) -> dict:
    with path.open("rb") as f:
        m = tomllib.load(f)
    return {
        "name": path.stem,
        "masses": [float(m["masses"][k]) for k in ("stance_leg", "swing_leg", "torso")],
        "lengths": [float(m["lengths"][k]) for k in ("stance_leg", "swing_leg", "torso")],
        "gravity": float(m["gravity"]),
    }


def derive(model: dict, cse: bool) -> tuple[ca.Function, ca.Function]:
    m1, m2, m3 = model["masses"]
    l1, l2, l3 = model["lengths"]
    g = model["gravity"]

    q = ca.SX.sym("q", 3)
    dq = ca.SX.sym("dq", 3)
    u = ca.SX.sym("u", 2)
    x = ca.vertcat(q, dq)
    s = [ca.sin(q[i]) for i in range(3)]
    c = [ca.cos(q[i]) for i in range(3)]

    # Points of the masses, eqs 1–6 (x right, z up, stance foot at the origin).
    r1 = ca.vertcat(0.5 * l1 * s[0], 0.5 * l1 * c[0])
    r2 = ca.vertcat(l1 * s[0] - 0.5 * l2 * s[1], l1 * c[0] - 0.5 * l2 * c[1])
    r3 = ca.vertcat(l1 * s[0] + 0.5 * l3 * s[2], l1 * c[0] + 0.5 * l3 * c[2])

    # Energies, eqs 13–16.
    T = 0
    V = 0
    for mi, ri in ((m1, r1), (m2, r2), (m3, r3)):
        vi = ca.jtimes(ri, q, dq)  # ṙ = ∂r/∂q · q̇
        T += 0.5 * mi * ca.dot(vi, vi)
        V += mi * g * ri[1]
    L = T - V

    # Eq 17 rearranged as eq 18: d/dt ∂L/∂q̇ = M q̈ + (∂/∂q ∂L/∂q̇) q̇.
    dL_ddq = ca.gradient(L, dq)
    M = ca.jacobian(dL_ddq, dq)
    h = ca.jtimes(dL_ddq, q, dq) - ca.gradient(L, q)  # C q̇ + G

    B = ca.DM([[1, 0], [0, 1], [-1, -1]])
    ddq = ca.solve(M, ca.mtimes(B, u) - h)

    J_x = ca.densify(ca.jacobian(ddq, x))
    J_u = ca.densify(ca.jacobian(ddq, u))

    opts = {"cse": True} if cse else {}
    fd = ca.Function("fd", [x, u], [ddq], ["x", "u"], ["ddq"], opts)
    fd_jac = ca.Function("fd_jac", [x, u], [ddq, J_x, J_u], ["x", "u"], ["ddq", "J_x", "J_u"], opts)
    return fd, fd_jac


def write_if_changed(path: Path, text: str) -> bool:
    if path.exists() and path.read_text() == text:
        return False
    path.write_text(text)
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=ROOT / "model" / "three_link.toml")
    ap.add_argument("--out", type=Path, default=ROOT / "target" / "casadi")
    ap.add_argument("--cc", default=os.environ.get("CC", "gcc"))
    ap.add_argument("--cflags", default="-O3 -march=native",
                    help="optimisation flags of the shared library (default: %(default)s)")
    ap.add_argument("--no-cse", action="store_true",
                    help="do not ask CasADi to eliminate common subexpressions (Function option 'cse')")
    ap.add_argument("--no-compile", action="store_true", help="only write the C source")
    a = ap.parse_args()

    model = load_model(a.model)
    fd, fd_jac = derive(model, cse=not a.no_cse)

    out = a.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    # CasADi writes into the working directory: generate in a scratch folder, then move.
    scratch = out / "gen.tmp"
    scratch.mkdir(exist_ok=True)
    cg = ca.CodeGenerator("biped_casadi.c", {"with_header": True})
    cg.add(fd)
    cg.add(fd_jac)
    cwd = os.getcwd()
    os.chdir(scratch)
    try:
        cg.generate()
    finally:
        os.chdir(cwd)
    changed = False
    for name in ("biped_casadi.c", "biped_casadi.h"):
        changed |= write_if_changed(out / name, (scratch / name).read_text())
    shutil.rmtree(scratch)

    meta = {
        "casadi_version": ca.__version__,
        "model": model,
        "cse": not a.no_cse,
        "cc": a.cc,
        "cflags": a.cflags,
        "functions": {
            f.name(): {"n_instructions": f.n_instructions(), "n_nodes": f.n_nodes()} for f in (fd, fd_jac)
        },
    }
    write_if_changed(out / "biped_casadi.json", json.dumps(meta, indent=2) + "\n")

    if a.no_compile:
        print(out / "biped_casadi.c")
        return 0

    lib = out / "libbiped_casadi.so"
    cmd = [a.cc, *a.cflags.split(), "-shared", "-fPIC", "-o", str(lib), str(out / "biped_casadi.c"), "-lm"]
    stamp = out / "libbiped_casadi.stamp"
    key = hashlib.sha256(((out / "biped_casadi.c").read_text() + "\0" + " ".join(cmd)).encode()).hexdigest()
    if changed or not lib.exists() or not stamp.exists() or stamp.read_text() != key:
        print("+", " ".join(cmd), file=sys.stderr)
        subprocess.run(cmd, check=True)
        stamp.write_text(key)
    print(lib)
    return 0


if __name__ == "__main__":
    sys.exit(main())
