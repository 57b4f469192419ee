"""Shared fixtures: the `biped` command-line tool the bindings are checked against."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _binary():
    """The `biped` binary: $BIPED, else the newer of target/{debug,release}/biped."""
    if os.environ.get("BIPED"):
        return Path(os.environ["BIPED"]).resolve()
    found = [p for p in (ROOT / "target/debug/biped", ROOT / "target/release/biped") if p.exists()]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


class Cli:
    """Runs the `biped` tool; `json` parses its --json output, `error` returns its message."""

    def __init__(self, path):
        self.path = path

    def run(self, *args):
        return subprocess.run(
            [str(self.path), *map(str, args)], capture_output=True, text=True, cwd=ROOT
        )

    def json(self, *args):
        r = self.run(*args, "--json")
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)

    def error(self, *args):
        """The first line of the error message (after `error: `) of a failing command."""
        r = self.run(*args)
        assert r.returncode == 1, (r.returncode, r.stdout, r.stderr)
        first = r.stderr.splitlines()[0]
        assert first.startswith("error: "), r.stderr
        return first[len("error: "):]


@pytest.fixture(scope="session")
def cli():
    path = _binary()
    if path is None:
        pytest.skip("no biped binary: build it with `cargo build -p biped` or set $BIPED")
    return Cli(path)


def message(excinfo):
    """The first line of a raised exception's message."""
    return str(excinfo.value).splitlines()[0]
