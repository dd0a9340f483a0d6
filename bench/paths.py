"""Where things are: the repository, the build directory, cargo's target directory."""

from __future__ import annotations

import json
import os
import subprocess
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BUILD = REPO / "build"
FMU = BUILD / "FunnelMRAC.fmu"
WORK = BUILD / "bench"
"""Scratch space of a benchmark run: extracted FMU, replayed inputs, mission logs, profiles."""


def cargo() -> str:
    return os.environ.get("CARGO", "cargo")


@cache
def target_dir() -> Path:
    """cargo's target directory (honours CARGO_TARGET_DIR and .cargo/config)."""
    out = subprocess.run(
        [cargo(), "metadata", "--format-version", "1", "--no-deps"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    )
    return Path(json.loads(out.stdout)["target_directory"])


def require_fmu(path: Path = FMU) -> Path:
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} not found: build it with `make fmu` (make bench does that first)"
        )
    return path
