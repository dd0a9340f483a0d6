"""Shared pytest fixtures."""

from __future__ import annotations

# --- FMU conformance fixtures (tests/python/test_fmu_*.py) ---------------------------------------------------
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fmu_harness import FMU3_PATH, FMU_PATH, FmuInfo, load_fmu_info

from sim.run.fmu_slave import FmuSlave


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    """build/FunnelMRAC.fmu; a missing FMU is a failure, not a skip."""
    if not FMU_PATH.is_file():
        pytest.fail(f"{FMU_PATH} is missing: run `make fmu` first", pytrace=False)
    return FMU_PATH


@pytest.fixture(scope="session")
def fmu3_path() -> Path:
    """build/FunnelMRAC-fmi3.fmu; a missing FMU is a failure, not a skip."""
    if not FMU3_PATH.is_file():
        pytest.fail(f"{FMU3_PATH} is missing: run `make fmu3` first", pytrace=False)
    return FMU3_PATH


@pytest.fixture(scope="session")
def fmu_info(
    fmu_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[FmuInfo]:
    """The FMU extracted once per session, its modelDescription and the name → value-reference map."""
    unzip_dir = tmp_path_factory.mktemp("fmu") / "FunnelMRAC"
    info = load_fmu_info(fmu_path, unzip_dir)
    yield info
    shutil.rmtree(unzip_dir, ignore_errors=True)


@pytest.fixture
def make_instance(fmu_path: Path) -> Iterator[Callable[..., FmuSlave]]:
    """Factory for instantiated FMUs (logging on, every message kept in ``records``); closed at teardown."""
    made: list[FmuSlave] = []

    def factory(name: str = "test") -> FmuSlave:
        slave = FmuSlave(
            fmu_path, instance_name=name, validate=False, keep_messages=10_000
        )
        made.append(slave)
        slave.instantiate(logging_on=True)
        return slave

    yield factory
    for slave in reversed(made):
        slave.close()
