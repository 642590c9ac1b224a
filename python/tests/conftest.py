"""Shared fixtures: the repository root and the command-line tool to compare against.

The tool is ``$CODESIGN_BIN`` or ``target/release/codesign`` (built by ``cargo build --release``
or ``cargo test --release``). Tests that compare with it are skipped when it is missing, except
under CI (``CI`` set), where that is an error.
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """``cli(*args)`` runs the tool in the repository root; returns the CompletedProcess."""
    exe = Path(os.environ.get("CODESIGN_BIN", ROOT / "target" / "release" / "codesign"))
    if not exe.is_file():
        if os.environ.get("CI"):
            pytest.fail(f"the codesign binary is missing: {exe}")
        pytest.skip(f"no codesign binary at {exe} (cargo build --release)")

    def run(*args, check=True):
        return subprocess.run(
            [str(exe), *map(str, args)], cwd=ROOT, capture_output=True, text=True, check=check
        )

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """``cli_json(*args)``: the tool's ``--json`` output, parsed."""

    def run(*args):
        return json.loads(cli(*args, "--json").stdout)

    return run


@pytest.fixture(autouse=True)
def in_root(monkeypatch):
    """Every test runs in the repository root (problem paths are relative to it)."""
    monkeypatch.chdir(ROOT)


def without(d, *keys):
    """A copy of dict ``d`` without ``keys``."""
    return {k: v for k, v in d.items() if k not in keys}
