"""Static compliance of build/FunnelMRAC.fmu: the two registry checkers plus the cheap checks they miss.

fmpy validate and fmutool -check read only the XML; the binary-side defects (library name, exports,
modelIdentifier) and the archive layout are checked here directly (reference notes §11–§12).
"""

from __future__ import annotations

import html
import json
import logging
import re
import shutil
import subprocess
import sys
import zipfile
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from fmpy.validation import validate_fmu
from fmu_harness import (
    FMI2_CS_FUNCTIONS,
    FMI3_FUNCTIONS,
    MODEL_IDENTIFIER,
    REPO_ROOT,
    SLOWDOWN,
    STEP_SIZE,
    STOP_TIME,
    FmuInfo,
)
from fmu_manipulation_toolbox.checker import get_checkers
from fmu_manipulation_toolbox.operations import FMU


def _tool(name: str) -> str:
    """A console script of the project venv (next to the running interpreter), else from PATH."""
    local = Path(sys.executable).parent / name
    if local.is_file():
        return str(local)
    found = shutil.which(name)
    assert found, f"{name} is not installed: run `make venv`"
    return found


def _run(*cmd: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        cmd, capture_output=True, text=True, timeout=120 * SLOWDOWN, check=False
    )


# --- the registry checkers -------------------------------------------------------------------------------------


def test_fmpy_validate_reports_no_problems(fmu_path: Path) -> None:
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "fmpy validate found problems:\n" + "\n".join(problems)
    cli = _run(_tool("fmpy"), "validate", str(fmu_path))
    assert cli.returncode == 0, (
        f"`fmpy validate` exited {cli.returncode}:\n{cli.stdout}{cli.stderr}"
    )
    assert "No problems found" in cli.stdout, cli.stdout


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(level=logging.ERROR)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def test_fmutool_checkers_report_no_error(fmu_path: Path) -> None:
    # The Python API of `fmutool -check`: every registered checker, errors collected from its logger.
    logger = logging.getLogger("fmu_manipulation_toolbox")
    errors = _Collect()
    logger.addHandler(errors)
    try:
        with FMU(str(fmu_path)) as fmu:
            for checker in get_checkers():
                fmu.apply_operation(checker(), None)
    finally:
        logger.removeHandler(errors)
    assert not errors.messages, "fmutool checkers found:\n" + "\n".join(errors.messages)


def test_fmutool_check_cli_exits_0(fmu_path: Path) -> None:
    cli = _run(_tool("fmutool"), "-input", str(fmu_path), "-check")
    assert cli.returncode == 0, (
        f"`fmutool -check` exited {cli.returncode}:\n{cli.stdout}{cli.stderr}"
    )


# --- what the checkers miss ----------------------------------------------------------------------------------


def test_model_identifier_is_a_c_identifier(fmu_info: FmuInfo) -> None:
    ident = fmu_info.model_identifier
    assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident), (
        f"modelIdentifier {ident!r} is not a C identifier"
    )
    assert ident == MODEL_IDENTIFIER
    assert fmu_info.md.fmiVersion == "2.0"
    assert fmu_info.md.modelExchange is None, "the FMU is Co-Simulation only"


def test_shared_library_is_named_after_the_model_identifier(fmu_info: FmuInfo) -> None:
    assert fmu_info.library_path.is_file(), (
        f"binaries/linux64/{fmu_info.model_identifier}.so is missing"
    )
    libs = sorted(
        p.name for p in (fmu_info.unzip_dir / "binaries" / "linux64").iterdir()
    )
    assert f"lib{fmu_info.model_identifier}.so" not in libs, (
        f"a lib-prefixed library is shipped: {libs}"
    )


def test_exports_exactly_the_fmi2_and_fmi3_functions(fmu_info: FmuInfo) -> None:
    """The 34 of FMI 2.0 CS and, for the FMI 3.0 FMU packed from the same library, every FMI 3.0 function."""
    assert shutil.which("nm"), (
        "nm is missing: install binutils (apt-get install -y binutils)"
    )
    nm = _run("nm", "-D", "--defined-only", str(fmu_info.library_path))
    assert nm.returncode == 0, nm.stderr
    exported: list[str] = []
    for line in nm.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 3:
            exported.append(parts[2].split("@")[0])
    fmi2 = [s for s in exported if s.startswith("fmi2")]
    assert len(fmi2) == 34, f"{len(fmi2)} fmi2* symbols exported: {sorted(fmi2)}"
    assert set(fmi2) == FMI2_CS_FUNCTIONS, (
        f"missing: {sorted(FMI2_CS_FUNCTIONS - set(fmi2))}, unexpected: {sorted(set(fmi2) - FMI2_CS_FUNCTIONS)}"
    )
    fmi3 = {s for s in exported if s.startswith("fmi3")}
    assert fmi3 == FMI3_FUNCTIONS, (
        f"missing: {sorted(FMI3_FUNCTIONS - fmi3)}, unexpected: {sorted(fmi3 - FMI3_FUNCTIONS)}"
    )
    others = sorted(set(exported) - FMI2_CS_FUNCTIONS - FMI3_FUNCTIONS)
    assert not others, f"the library exports more than the FMI functions: {others}"
    functions = {
        line.split()[2].split("@")[0]
        for line in nm.stdout.splitlines()
        if " T " in line
    }
    assert FMI2_CS_FUNCTIONS | FMI3_FUNCTIONS <= functions, (
        "every fmi2* and fmi3* export must be a function in .text"
    )


# The C runtime every Linux host has; anything else would have to be shipped inside the FMU.
SYSTEM_LIBRARIES = {
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "ld-linux-x86-64.so.2",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
}


def test_library_needs_only_the_system_c_runtime(fmu_info: FmuInfo) -> None:
    assert shutil.which("readelf"), (
        "readelf is missing: install binutils (apt-get install -y binutils)"
    )
    dynamic = _run("readelf", "-d", str(fmu_info.library_path))
    assert dynamic.returncode == 0, dynamic.stderr
    needed = set(
        re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dynamic.stdout)
    )
    assert needed, f"no NEEDED entries parsed from readelf -d:\n{dynamic.stdout}"
    assert needed <= SYSTEM_LIBRARIES, (
        f"the FMU's library needs non-system libraries: {sorted(needed - SYSTEM_LIBRARIES)}"
    )


def test_value_references_are_unique_per_base_type(fmu_info: FmuInfo) -> None:
    # Enumerations are read and written with fmi2Get/SetInteger: they share the Integer space.
    space = {
        "Real": "Real",
        "Integer": "Integer",
        "Enumeration": "Integer",
        "Boolean": "Boolean",
        "String": "String",
    }
    counts: Counter[tuple[str, int]] = Counter(
        (space[str(v.type)], int(v.valueReference)) for v in fmu_info.md.modelVariables
    )
    duplicates = {key: n for key, n in counts.items() if n > 1}
    assert not duplicates, f"value references used more than once: {duplicates}"
    names = Counter(str(v.name) for v in fmu_info.md.modelVariables)
    assert all(n == 1 for n in names.values()), (
        f"duplicate names: {[k for k, n in names.items() if n > 1]}"
    )


def test_zip_layout_forward_slashes_and_deflate(fmu_path: Path) -> None:
    with zipfile.ZipFile(fmu_path) as archive:
        infos = archive.infolist()
        assert archive.testzip() is None, "a zip entry has a bad CRC"
    names = [i.filename for i in infos]
    assert "modelDescription.xml" in names, (
        f"modelDescription.xml is not at the archive root: {names}"
    )
    for info in infos:
        assert "\\" not in info.filename, f"backslash in zip entry {info.filename!r}"
        assert not info.filename.startswith("/") and ".." not in info.filename.split(
            "/"
        ), info.filename
        assert info.flag_bits & 0x1 == 0, f"{info.filename} is encrypted"
        if info.is_dir():
            continue
        assert info.compress_type == zipfile.ZIP_DEFLATED, (
            f"{info.filename} uses compression method {info.compress_type}, expected 8 (deflate)"
        )
    roots = {n.split("/")[0] for n in names}
    assert roots <= {
        "modelDescription.xml",
        "binaries",
        "resources",
        "documentation",
        "sources",
        "extra",
    }, roots


def _json_files(root: Path) -> dict[Path, Any]:
    files: dict[Path, Any] = {}
    for path in sorted(root.rglob("*.json")):
        try:
            files[path] = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as e:  # pragma: no cover - reported below
            pytest.fail(
                f"{path.relative_to(root)} in resources/ is not valid JSON: {e}"
            )
    return files


def test_resources_hold_the_default_gains_and_the_mission(fmu_info: FmuInfo) -> None:
    resources = fmu_info.unzip_dir / "resources"
    assert resources.is_dir(), "the FMU has no resources/ folder"
    shipped = _json_files(resources)
    gains = json.loads(
        (REPO_ROOT / "config" / "gains" / "funnel.json").read_text(encoding="utf-8")
    )
    mission = json.loads(
        (REPO_ROOT / "config" / "missions" / "lemniscate.json").read_text(
            encoding="utf-8"
        )
    )
    rel = {str(p.relative_to(resources)): content for p, content in shipped.items()}
    assert gains in rel.values(), (
        f"config/gains/funnel.json is not in resources/ (found {sorted(rel)})"
    )
    assert mission in rel.values(), (
        f"config/missions/lemniscate.json is not in resources/ (found {sorted(rel)})"
    )
    # An empty gains_file / mission_file means "the defaults in resources/"; anything else must name a file.
    for name in ("gains_file", "mission_file"):
        start = str(fmu_info.var(name).start or "")
        if start:
            assert (resources / start).is_file() or Path(start).is_file(), (
                f"{name} start value {start!r} names no file in resources/ ({sorted(rel)})"
            )


def test_documentation_index_lists_the_interface(fmu_info: FmuInfo) -> None:
    index = fmu_info.unzip_dir / "documentation" / "index.html"
    assert index.is_file(), "documentation/index.html is missing"
    text = index.read_text(encoding="utf-8")
    assert "<html" in text.lower(), "documentation/index.html is not an HTML document"
    missing = [
        str(v.name)
        for v in fmu_info.md.modelVariables
        if html.escape(str(v.name)) not in text
    ]
    assert not missing, (
        f"documentation/index.html does not list {len(missing)} variables: {missing}"
    )


def test_packaged_model_description_is_the_committed_one(fmu_info: FmuInfo) -> None:
    committed = REPO_ROOT / "modelDescription" / "modelDescription.xml"
    assert committed.is_file(), (
        f"{committed} is missing: the generated modelDescription must be committed"
    )
    packaged = (fmu_info.unzip_dir / "modelDescription.xml").read_bytes()
    assert packaged == committed.read_bytes(), (
        "build/FunnelMRAC.fmu carries a modelDescription.xml that differs from modelDescription/modelDescription.xml:"
        " regenerate and commit it, then run `make fmu`"
    )


def test_co_simulation_capabilities_needed_by_the_suites(fmu_info: FmuInfo) -> None:
    cs = fmu_info.md.coSimulation
    assert cs is not None
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate, (
        "FMU state get/set and serialization are required"
    )
    assert not cs.canBeInstantiatedOnlyOncePerProcess, (
        "several instances per process are required"
    )
    assert not cs.needsExecutionTool
    assert cs.canNotUseMemoryManagementFunctions, (
        "a Rust FMU allocates with its own allocator"
    )
    de = fmu_info.md.defaultExperiment
    assert de is not None, "no DefaultExperiment"
    assert float(de.startTime or 0.0) == 0.0
    assert float(de.stopTime) == STOP_TIME
    assert float(de.stepSize) == STEP_SIZE
    assert "logStatusError" in fmu_info.log_categories, fmu_info.log_categories
