"""Shared fixtures: the repository, its domains and the porl binary."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DOMAINS = REPO / "domains"
FIXTURES = REPO / "tests" / "fixtures"
BUNDLED = sorted(p.stem for p in DOMAINS.glob("*.dom"))
#: The domains small enough to enumerate in a test (P, the export).
SMALL = [d for d in BUNDLED if d not in ("breakfast", "tidy_5")]


def porl_bin() -> Path:
    """The porl binary: $PORL_BIN (which CI sets), else the newest build."""
    if os.environ.get("PORL_BIN"):
        path = Path(os.environ["PORL_BIN"])
        assert path.is_file(), f"PORL_BIN={path} does not exist"
        return path
    builds = [REPO / "target" / p / "porl" for p in ("release", "debug")]
    builds = [b for b in builds if b.is_file()]
    if not builds:
        pytest.skip("no porl binary: build it with `cargo build` or set PORL_BIN")
    return max(builds, key=lambda b: b.stat().st_mtime)


@pytest.fixture(scope="session")
def porl_cli():
    """Run the porl command line, returning its standard output."""
    exe = porl_bin()

    def run(*args: str, check: bool = True) -> subprocess.CompletedProcess:
        env = dict(os.environ, NO_COLOR="1")
        env.pop("RUST_BACKTRACE", None)
        done = subprocess.run(
            [str(exe), *map(str, args)], capture_output=True, text=True, env=env, cwd=REPO
        )
        if check and done.returncode != 0:
            raise AssertionError(f"porl {' '.join(map(str, args))} failed:\n{done.stderr}")
        return done

    return run
