"""Shared fixtures: the repository root, the `raps` binary the CLI comparisons run (built by
`cargo build --release`; `RAPS_BIN` names another), and a helper that runs it."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def raps_bin() -> Path:
    if os.environ.get("RAPS_BIN"):
        return Path(os.environ["RAPS_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "raps"


@pytest.fixture(scope="session")
def cli():
    """Runs the command line; returns its stdout (fails the test on a non-zero exit)."""
    exe = raps_bin()
    if not exe.exists():
        pytest.fail(f"{exe} not found: run `cargo build --release` first (or set RAPS_BIN)")

    def run(*args, cwd=None):
        env = dict(os.environ, NODEVICE_SELECT="1")
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env)
        assert p.returncode == 0, f"raps {' '.join(map(str, args))}: {p.stderr}"
        return p.stdout

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    def run(*args):
        return json.loads(cli(*args))

    return run
