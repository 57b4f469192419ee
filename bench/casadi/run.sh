#!/usr/bin/env bash
# Side-by-side timing of our generated dynamics against CasADi's generated C of the same model.
#
#   bench/casadi/run.sh [extra args of `biped bench dynamics`, e.g. --rounds 101]
#
# 1. a venv with casadi==3.8.2 (bench/casadi/requirements.txt), made once;
# 2. bench/casadi/generate.py: the model derived in CasADi, C generated, and
#    gcc -O3 -march=native -shared -fPIC into target/casadi/libbiped_casadi.so;
# 3. the tool with the `casadi` feature (the default tool has no --casadi and loads no library
#    at run time): cargo build --release -p biped --no-default-features --features casadi,
#    in a target directory of its own, so that target/release/biped stays the product's;
# 4. `biped bench dynamics --casadi target/casadi/libbiped_casadi.so --json "$@"`.
#
# Needs python3 (3.11+, for tomllib) with pip and venv, gcc and cargo. Every step is skipped when
# its result is up to date; the first build of the tool takes minutes (without Symbolica: the
# committed generated/ is used). Environment:
#   BIPED        a biped binary built with `--features casadi`, used instead of building one
#   CASADI_TARGET_DIR  the target directory of that build
#                (default: ${CARGO_TARGET_DIR:-target}/casadi/cargo)
#   CASADI_VENV  the venv (default: target/casadi-venv)
#   PYTHON       the interpreter the venv is made from (default: python3)
#   CC, CFLAGS   compiler and flags of the library (default: gcc, "-O3 -march=native")
#   C_HARNESS=1  also build and run bench/casadi/harness.c, CasADi timed from C alone
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"

venv="${CASADI_VENV:-$root/target/casadi-venv}"
out="$root/target/casadi"
target_dir="${CARGO_TARGET_DIR:-$root/target}"
build_dir="${CASADI_TARGET_DIR:-$target_dir/casadi/cargo}"
biped="${BIPED:-$build_dir/release/biped}"
want="$(sed -n 's/^casadi==//p' "$here/requirements.txt")"

if ! "$venv/bin/python" -c "import casadi, sys; sys.exit(casadi.__version__ != '$want')" 2>/dev/null; then
    echo "run.sh: installing casadi $want into $venv" >&2
    "${PYTHON:-python3}" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi

lib="$("$venv/bin/python" "$here/generate.py" --out "$out" --cc "${CC:-gcc}" --cflags "${CFLAGS:--O3 -march=native}")"

if [[ "${C_HARNESS:-0}" == 1 ]]; then
    "${CC:-gcc}" ${CFLAGS:--O3 -march=native} -I"$out" -o "$out/harness" "$here/harness.c" \
        -L"$out" -lbiped_casadi -Wl,-rpath,"$out" -lm
    "$out/harness" >&2
fi

if [[ -z "${BIPED:-}" ]]; then
    cargo build --release --quiet -p biped --no-default-features --features casadi \
        --target-dir "$build_dir" >&2
fi
if [[ ! -x "$biped" ]]; then
    echo "run.sh: no biped binary at $biped" >&2
    exit 1
fi
exec "$biped" bench dynamics --casadi "$lib" --json "$@"
