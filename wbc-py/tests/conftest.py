"""Shared fixtures: the repository root and the `wbc` command-line tool the tests compare
against (``WBC_BIN``, else ``target/release/wbc``, built by ``cargo build --release -p
wbc-host --bin wbc`` when missing)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def wbc_bin() -> str:
    exe = os.environ.get("WBC_BIN")
    if exe:
        return exe
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    exe = target / "release" / "wbc"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "wbc-host", "--bin", "wbc"],
            cwd=ROOT,
            check=True,
        )
    return str(exe)
