"""The compiled programs of this workspace that sim runs (``target/release/<name>``, ``cargo build --release``):
one lookup, with an environment variable naming another build of the same program (a cluster node's, say)."""

from __future__ import annotations

import os
from pathlib import Path

RELEASE_DIR = Path(__file__).resolve().parent.parent / "target" / "release"


def workspace_program(env: str, built: Path, error: type[Exception]) -> Path | None:
    """The program ``$env`` names (``error`` if that is not an executable file), else ``built`` if it is built,
    else None (the caller says how to build it, or falls back)."""
    named = os.environ.get(env)
    if named:
        path = Path(named)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise error(
                f"{env}={named} is not an executable file; unset it to use {built}"
            )
        return path
    return built if built.is_file() else None
