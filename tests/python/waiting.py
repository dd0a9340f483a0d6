"""Waiting on a child process's log from a test: campaigns print their scheduler address, progress and rows."""

from __future__ import annotations

import re
import time
from pathlib import Path


def wait_for(path: Path, pattern: str, timeout: float = 60.0) -> str:
    """The first group of `pattern` once it appears in the file at `path`; TimeoutError with the file's text."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = re.search(pattern, path.read_text() if path.exists() else "")
        if m:
            return m.group(1)
        time.sleep(0.2)
    raise TimeoutError(
        f"{pattern!r} not in {path} after {timeout} s:\n{path.read_text()}"
    )
