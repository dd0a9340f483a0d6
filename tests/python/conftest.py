"""Shared pytest fixtures."""

from __future__ import annotations

# --- FMU conformance fixtures (tests/python/test_fmu_*.py) ---------------------------------------------------
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from fmu_harness import FMU_PATH, FmuInfo, Instance, load_fmu_info


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    """build/FunnelMRAC.fmu; a missing FMU is a failure, not a skip."""
    if not FMU_PATH.is_file():
        pytest.fail(f"{FMU_PATH} is missing: run `make fmu` first", pytrace=False)
    return FMU_PATH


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
def make_instance(fmu_info: FmuInfo) -> Iterator[Callable[..., Instance]]:
    """Factory for instances with a capturing logger; every instance is freed at teardown."""
    made: list[Instance] = []

    def factory(
        name: str | None = None, *, info: FmuInfo | None = None, **kwargs: Any
    ) -> Instance:
        inst = Instance(info or fmu_info, name, **kwargs)
        made.append(inst)
        return inst

    yield factory
    for inst in reversed(made):
        inst.free()


@pytest.fixture
def instance(make_instance: Callable[..., Instance]) -> Instance:
    """One instantiated instance (logging on), not yet initialized."""
    return make_instance()
