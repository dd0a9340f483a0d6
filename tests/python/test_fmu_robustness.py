"""Hostile-host robustness: NULL instance pointers, odd resource paths, relative file parameters, read-back."""

from __future__ import annotations

import ctypes
import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from fmu_harness import (
    FMI2_CS_FUNCTIONS,
    FmuInfo,
    Instance,
    Status,
    copy_unzipped,
    run_steps,
)

# Functions whose first argument is not an fmi2Component (they cannot be given a NULL instance).
_NO_COMPONENT = {"fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate"}


def _null_probe(library: str) -> None:
    """Child process: call every fmi2* function that takes an instance with NULL (and NULL/0 arrays)."""
    lib = ctypes.CDLL(library)
    results: dict[str, object] = {}
    null = ctypes.c_void_p(None)
    for name in sorted(FMI2_CS_FUNCTIONS - _NO_COMPONENT):
        f = getattr(lib, name)
        if name == "fmi2FreeInstance":
            f.restype = None
            f(null)
            results[name] = "returned"
            continue
        f.restype = ctypes.c_int
        # Up to 7 further pointer/size arguments, all NULL / 0: enough for every signature in FMI 2.0.
        results[name] = int(f(null, *([null] * 7)))
    print(json.dumps(results))


def test_null_instance_is_an_error_never_a_crash(fmu_info: FmuInfo) -> None:
    code = f"import test_fmu_robustness as t; t._null_probe({str(fmu_info.library_path)!r})"
    child = subprocess.run(
        [sys.executable, "-c", code],
        cwd=Path(__file__).parent,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert child.returncode == 0, (
        f"calling fmi2* functions with a NULL instance killed the process (exit {child.returncode}):\n"
        f"{child.stderr[-3000:]}"
    )
    results = json.loads(child.stdout.strip().splitlines()[-1])
    wrong = {
        name: status
        for name, status in results.items()
        if name != "fmi2FreeInstance" and status not in (Status.ERROR, Status.FATAL)
    }
    assert not wrong, f"functions that did not refuse a NULL instance: {wrong}"


def test_resources_in_a_directory_with_spaces_and_percent_signs(
    fmu_info: FmuInfo, tmp_path: Path, make_instance: Callable[..., Instance]
) -> None:
    """fmuResourceLocation is a file URI: the FMU must percent-decode it to find its default gains."""
    odd = copy_unzipped(fmu_info, tmp_path / "a dir with spaces, 100% odd & ü")
    inst = make_instance(info=odd)
    inst.initialize()
    rows = run_steps(inst, 20)
    assert np.isfinite(rows).all()
    reference = make_instance()
    reference.initialize()
    assert np.array_equal(rows, run_steps(reference, 20)), (
        "the same defaults must fly the same"
    )


def test_relative_gains_file_is_found_in_resources(
    fmu_info: FmuInfo, make_instance: Callable[..., Instance]
) -> None:
    explicit = make_instance()
    explicit.initialize(
        parameters={
            "controller": "classical",
            "gains_file": str(
                fmu_info.unzip_dir / "resources" / "gains" / "classical.json"
            ),
        }
    )
    relative = make_instance()
    relative.initialize(
        parameters={"controller": "classical", "gains_file": "gains/classical.json"}
    )
    assert np.array_equal(
        run_steps(explicit, 50, seed=2), run_steps(relative, 50, seed=2)
    )


def test_parameters_read_back_as_set(
    instance: Instance, fmu_info: FmuInfo, tmp_path: Path
) -> None:
    gains = fmu_info.unzip_dir / "resources" / "gains" / "classical.json"
    instance.initialize(
        parameters={
            "controller": "classical",
            "gains_file": str(gains),
            "funnel.u_max": 44.0,
        }
    )
    assert instance.fmu.getString([fmu_info.vr("gains_file")]) == [str(gains).encode()]
    controller = instance.fmu.getInteger([fmu_info.vr("controller")])
    assert controller == [fmu_info.enumeration_items("controller")["classical"]]
    assert instance.get_real("funnel.u_max") == 44.0
    assert instance.fmu.getString([fmu_info.vr("mission_file")]) == [b""]
