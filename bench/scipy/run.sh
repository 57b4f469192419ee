#!/usr/bin/env bash
# Side-by-side timing of the 30-step walk: scipy solve_ivp (the report's way) against our simulator.
#
#   bench/scipy/run.sh [extra args of `walk.py bench`, e.g. --rounds 9 --biped-rounds 11]
#
# 1. a venv with numpy, scipy and sympy pinned by bench/scipy/requirements.txt, made once;
# 2. bench/scipy/walk.py bench: the model derived and lambdified with SymPy (timed), then in one
#    run, alternating for --rounds rounds (default 5), the walk by solve_ivp RK45 at rtol 1e-8
#    with two right-hand sides: the numpy closed form at atol 1e-6 (scipy's default) and 1e-10,
#    the report's SymPy-lambdified M, C, G at atol 1e-6, and `biped bench walk --json`; then the
#    same walk by `biped walk --json` as a cross-check, and the two peers against each other;
# 3. one JSON object on stdout: scipy_walk_30_steps_s (numpy peer),
#    scipy_walk_30_steps_s_atol_1e-10, scipy_lambdify_walk_30_steps_s, walk_30_steps_ms,
#    walk_30_steps_ms_default_atol, speedup (numpy peer, atol 1e-6 against 1e-6),
#    speedup_atol_1e-10, speedup_vs_lambdify (atol 1e-6), lambdify_derivation_s,
#    steady_velocity_scipy, steady_velocity_scipy_lambdify, steady_velocity_ours,
#    max_impact_time_diff_s (atol 1e-10 on both sides), max_impact_time_diff_s_lambdify_vs_numpy,
#    scipy_nfev, scipy_lambdify_nfev, and the per-round samples, load averages and versions.
#
# Needs python3 (3.11+, for tomllib) with pip and venv. The venv is made only when it is missing
# or holds other versions than the pins. Environment:
#   BIPED        the biped binary (default: ${CARGO_TARGET_DIR:-target}/release/biped). It is not
#                built here; build it without the `regenerate` feature:
#                cargo build --release -p biped --no-default-features
#   SCIPY_VENV   the venv (default: target/scipy-venv)
#   PYTHON       the interpreter the venv is made from (default: python3)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"

venv="${SCIPY_VENV:-$root/target/scipy-venv}"
target_dir="${CARGO_TARGET_DIR:-$root/target}"
biped="${BIPED:-$target_dir/release/biped}"
want_numpy="$(sed -n 's/^numpy==//p' "$here/requirements.txt")"
want_scipy="$(sed -n 's/^scipy==//p' "$here/requirements.txt")"
want_sympy="$(sed -n 's/^sympy==//p' "$here/requirements.txt")"

if ! "$venv/bin/python" -c "import numpy, scipy, sympy, sys; sys.exit((numpy.__version__, scipy.__version__, sympy.__version__) != ('$want_numpy', '$want_scipy', '$want_sympy'))" 2>/dev/null; then
    echo "run.sh: installing numpy $want_numpy, scipy $want_scipy and sympy $want_sympy into $venv" >&2
    "${PYTHON:-python3}" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi

if [[ ! -x "$biped" ]]; then
    echo "run.sh: no biped binary at $biped; build it with" >&2
    echo "  cargo build --release -p biped --no-default-features   (or set BIPED=path)" >&2
    exit 1
fi
echo "run.sh: $(uptime)" >&2
exec "$venv/bin/python" "$here/walk.py" bench --biped "$biped" "$@"
