"""Every Makefile entry point installs its Debian packages before it compiles or runs anything.

On a fresh machine the first `cargo` (bindgen needs libclang-dev), the first Python (exudyn's wheel links
libGL) or the first valgrind fails unless `debs` ran before it. A target that worked only because an earlier
run had installed the packages is exactly the green run that hides a missing step, so this reads the
Makefile's own dry run (`make -n TARGET`) of every target it declares, instead of a list kept by hand: the
next target added without `debs` fails here.
"""

from __future__ import annotations

import re
import shlex
import subprocess
from functools import cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MAKEFILE = REPO / "Makefile"

# The package check is the `debs` recipe: the only place that asks dpkg what is installed.
PACKAGE_CHECK = "dpkg-query -W"
# Commands that need a Debian package somewhere below them (directly, or through a crate or wheel they build
# or import). Anything run from the venv counts: the venv's Python loads exudyn, and fmpy/fmutool/ruff/mypy
# start that Python.
NEEDS_PACKAGES = {"cargo", "python", "python3", "pip", "pip3", "valgrind"}
# Targets that run no compiler, interpreter or checker at all.
NO_PACKAGES_NEEDED = {"debs", "clean"}
_ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=")


def declared_targets(makefile: str) -> list[str]:
    """The explicit targets of the Makefile: rule lines `name: …`, not variables, not special targets."""
    targets: list[str] = []
    for line in makefile.splitlines():
        m = re.match(r"^([A-Za-z0-9][A-Za-z0-9_.-]*)\s*:(?!=)", line)
        if m and m.group(1) not in targets:
            targets.append(m.group(1))
    return targets


def program(command: str) -> str | None:
    """The program a recipe line starts (after `VAR=value` prefixes), as written, or None."""
    try:
        words = shlex.split(command, comments=False)
    except ValueError:
        words = command.split()
    return next((w for w in words if not _ASSIGNMENT.match(w)), None)


def needs_packages(command: str) -> bool:
    name = program(command)
    if name is None:
        return False
    return name.rsplit("/", 1)[-1] in NEEDS_PACKAGES or f"/{name}".startswith(
        "/.venv/bin/"
    )


def first_needing_packages(dry_run: list[str]) -> int | None:
    return next((i for i, line in enumerate(dry_run) if needs_packages(line)), None)


@cache  # two checks read each target's dry run
def dry_run(target: str) -> list[str]:
    proc = subprocess.run(
        ["make", "-n", "--no-print-directory", target],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, f"make -n {target} failed:\n{proc.stderr}"
    return [line.strip() for line in proc.stdout.splitlines() if line.strip()]


def package_check_problem(target: str, lines: list[str]) -> str | None:
    """Why `target`'s dry run is not safe on a fresh machine, or None."""
    first = first_needing_packages(lines)
    if first is None:
        return None
    checks = [i for i, line in enumerate(lines) if PACKAGE_CHECK in line]
    if not checks or checks[0] > first:
        return (
            f"`make {target}` runs `{lines[first][:100]}` (dry-run line {first + 1}) before the package check "
            f"(`{PACKAGE_CHECK}` of the `debs` target): add `debs` as the first prerequisite of `{target}`"
        )
    return None


def test_the_makefile_declares_the_entry_points() -> None:
    targets = declared_targets(MAKEFILE.read_text())
    for name in (
        "test",
        "sim",
        "bench",
        "fmu",
        "memcheck",
        "fuzz",
        "ssp",
        "flight-csv",
        "funnel-mrac",
    ):
        assert name in targets


@pytest.mark.parametrize(
    "target",
    [t for t in declared_targets(MAKEFILE.read_text()) if t not in NO_PACKAGES_NEEDED],
)
def test_every_target_checks_its_packages_before_it_builds_or_runs(target: str) -> None:
    problem = package_check_problem(target, dry_run(target))
    assert problem is None, problem


# sim.plant.airframe runs the airframe checker (cli/) on every airframe it loads, and the venv's Python imports it.
CHECKER_BUILD = "cargo build --release -q -p funnel-mrac-cli"


def checker_problem(target: str, lines: list[str]) -> str | None:
    """Why `target`'s dry run would run the project's Python before the airframe checker is built, or None."""
    first = next(
        (i for i, line in enumerate(lines) if program(line) == ".venv/bin/python"),
        None,
    )
    if first is None:
        return None
    if not any(CHECKER_BUILD in line for line in lines[:first]):
        return (
            f"`make {target}` runs `{lines[first][:100]}` (dry-run line {first + 1}) before it builds the "
            f"airframe checker (`{CHECKER_BUILD}`): make `{target}` depend on `venv` or `funnel-mrac`"
        )
    return None


@pytest.mark.parametrize(
    "target",
    [t for t in declared_targets(MAKEFILE.read_text()) if t not in NO_PACKAGES_NEEDED],
)
def test_every_target_builds_the_airframe_checker_before_it_runs_python(
    target: str,
) -> None:
    problem = checker_problem(target, dry_run(target))
    assert problem is None, problem


def test_a_target_running_python_without_the_checker_is_caught() -> None:
    late = [".venv/bin/python -m sim all", CHECKER_BUILD]
    problem = checker_problem("sim", late)
    assert problem is not None and "`sim`" in problem and "funnel-mrac-cli" in problem
    assert checker_problem("sim", late[::-1]) is None
    assert checker_problem("py-lint", [".venv/bin/ruff check sim"]) is None


def test_a_target_without_the_package_check_is_caught() -> None:
    """The rule above can fail: a dry run that starts cargo before dpkg is named, one that checks first is not."""
    late = [
        "cargo build --release -p funnel-mrac-fmu",
        "missing=\"\"; for p in x; do dpkg-query -W -f='${Status}' $p; done",
    ]
    problem = package_check_problem("fmu", late)
    assert problem is not None and "cargo build" in problem and "`fmu`" in problem
    assert package_check_problem("fmu", late[::-1]) is None
    assert package_check_problem("clean", ["rm -rf build target .venv"]) is None
    venv_first = [".venv/bin/ruff check sim", "dpkg-query -W x"]
    assert package_check_problem("py-lint", venv_first) is not None
    assert needs_packages("FUNNEL_MRAC_AIRFRAME=quad cargo test -q")
    assert needs_packages(".venv/bin/fmpy validate build/FunnelMRAC.fmu")
    assert not needs_packages("touch .venv/.installed")
