"""The commit-message convention of CONTRIBUTING.md, as one rule used by the commit-msg hook and by make test.

Standard library only: `.githooks/commit-msg` runs it with the system Python before any venv exists.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

MAX_SUBJECT = 72
CONVENTION_START = "a1ce24a"
"""The last commit before the convention; every commit after it is checked."""
# Words ending like a past tense or a gerund that are imperatives all the same.
_IMPERATIVE_EXCEPTIONS = {
    "embed",
    "speed",
    "feed",
    "seed",
    "shed",
    "need",
    "bleed",
    "bring",
    "string",
}


def message_problems(message: str) -> list[str]:
    """What breaks the convention in one commit message (comment lines, as git strips them, ignored)."""
    lines = [line for line in message.splitlines() if not line.startswith("#")]
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines or not lines[0].strip():
        return ["the subject line is empty"]
    subject = lines[0]
    problems: list[str] = []
    if len(subject) > MAX_SUBJECT:
        problems.append(
            f"the subject has {len(subject)} characters, more than {MAX_SUBJECT}"
        )
    if subject.rstrip().endswith("."):
        problems.append("the subject ends with a period")
    if subject.startswith("Merge "):
        return problems
    first = subject.split()[0].lower().rstrip(":,")
    if first not in _IMPERATIVE_EXCEPTIONS and (
        first.endswith("ed") or first.endswith("ing")
    ):
        problems.append(
            f"the subject starts with {subject.split()[0]!r}: use the imperative (e.g. 'Add', 'Fix')"
        )
    if len(lines) < 2:
        problems.append("there is no body: say why, and give the figures")
    elif lines[1].strip():
        problems.append("the second line must be blank (subject, blank line, body)")
    elif not any(line.strip() for line in lines[2:]):
        problems.append("there is no body: say why, and give the figures")
    return problems


def commits_since(base: str, repo: Path) -> list[tuple[str, str]]:
    """(sha, full message) of every commit reachable from HEAD and not from `base`, oldest first."""
    out = subprocess.run(
        ["git", "log", "--reverse", "--format=%H%x00%B%x01", f"{base}..HEAD"],
        cwd=repo,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    commits = []
    for record in out.split("\x01"):
        record = record.lstrip("\n")
        if record:
            sha, _, body = record.partition("\x00")
            commits.append((sha, body))
    return commits


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--message-file", type=Path, required=True)
    args = parser.parse_args(argv)
    problems = message_problems(args.message_file.read_text())
    for p in problems:
        print(
            f"commit message: {p} (CONTRIBUTING.md, 'Commit messages')", file=sys.stderr
        )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
