"""Every commit since the convention started reads as history (CONTRIBUTING.md): short imperative subject, body."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from history import CONVENTION_START, commits_since, message_problems

REPO = Path(__file__).resolve().parents[2]


def _git(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True)


def test_every_commit_since_the_convention_follows_it() -> None:
    if _git("rev-parse", "--git-dir").returncode != 0:
        pytest.skip("not a git checkout: there is no history to check")
    if (
        _git(
            "rev-parse", "--quiet", "--verify", f"{CONVENTION_START}^{{commit}}"
        ).returncode
        != 0
    ):
        shallow = _git("rev-parse", "--is-shallow-repository").stdout.strip() == "true"
        assert shallow, (
            f"commit {CONVENTION_START} (where the convention starts) is not in this history"
        )
        pytest.skip(
            f"shallow clone without {CONVENTION_START}: run `git fetch --unshallow` to check history"
        )
    bad = {
        sha[:10]: (msg.splitlines() or [""])[0][:90] + " → " + "; ".join(problems)
        for sha, msg in commits_since(CONVENTION_START, REPO)
        if (problems := message_problems(msg))
    }
    assert not bad, "commits that break CONTRIBUTING.md's convention:\n" + "\n".join(
        f"  {sha} {why}" for sha, why in bad.items()
    )


@pytest.mark.parametrize(
    ("message", "expected"),
    [
        ("Add the latency parameter\n\nWhy and figures.\n", None),
        ("Merge branch 'latency'\n", None),
        ("Embed the animation in the report\n\nBecause.\n", None),
        ("x" * 73 + "\n\nbody\n", "73 characters"),
        ("Added the parameter\n\nbody\n", "imperative"),
        ("Adding the parameter\n\nbody\n", "imperative"),
        ("Add the parameter.\n\nbody\n", "period"),
        ("Add the parameter\nno blank line\n", "second line must be blank"),
        ("Add the parameter\n", "no body"),
        ("Add the parameter\n\n# only a comment\n", "no body"),
        ("\n\nbody\n", "empty"),
    ],
)
def test_the_rule_accepts_and_refuses(message: str, expected: str | None) -> None:
    problems = message_problems(message)
    if expected is None:
        assert problems == []
    else:
        assert any(expected in p for p in problems), problems


def test_the_hook_refuses_a_long_subject(tmp_path: Path) -> None:
    msg = tmp_path / "COMMIT_EDITMSG"
    msg.write_text("y" * 80 + "\n\nbody\n")
    proc = subprocess.run(
        [str(REPO / ".githooks" / "commit-msg"), str(msg)],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 1 and "80 characters" in proc.stderr
    msg.write_text("Fix the hook\n\nbody\n")
    proc = subprocess.run(
        [str(REPO / ".githooks" / "commit-msg"), str(msg)],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
