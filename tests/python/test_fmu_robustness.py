"""Hostile-host robustness: NULL instance pointers, odd resource paths, relative file parameters, read-back."""

from __future__ import annotations

import ctypes
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
from fmu_harness import (
    FMI2_CS_FUNCTIONS,
    FmuInfo,
    Instance,
    Status,
    copy_unzipped,
    run_probe,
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
    child = run_probe(code, timeout=60)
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


def _instantiate_probe(library: str, guid: str, resources: str) -> None:
    """Child process: fmi2Instantiate with NULL or odd arguments; each must return NULL or a usable instance."""
    from fmpy.fmi2 import fmi2CallbackFunctions

    lib = ctypes.CDLL(library)
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_char_p,
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.c_int,
    ]
    lib.fmi2SetupExperiment.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.c_double,
        ctypes.c_double,
    ]
    lib.fmi2SetupExperiment.argtypes += [ctypes.c_int, ctypes.c_double]
    lib.fmi2EnterInitializationMode.argtypes = [ctypes.c_void_p]
    lib.fmi2ExitInitializationMode.argtypes = [ctypes.c_void_p]
    lib.fmi2DoStep.argtypes = [
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_int,
    ]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    lib.fmi2FreeInstance.restype = None
    no_logger = fmi2CallbackFunctions()  # every callback NULL
    cases = {
        "NULL instance name": (
            None,
            guid.encode(),
            resources.encode(),
            ctypes.byref(no_logger),
        ),
        "NULL GUID": (b"x", None, resources.encode(), ctypes.byref(no_logger)),
        "NULL resource location": (b"x", guid.encode(), None, ctypes.byref(no_logger)),
        "NULL callbacks": (b"x", guid.encode(), resources.encode(), None),
        "callbacks without a logger": (
            b"x",
            guid.encode(),
            resources.encode(),
            ctypes.byref(no_logger),
        ),
    }
    results: dict[str, object] = {}
    for label, (name, token, location, callbacks) in cases.items():
        c = lib.fmi2Instantiate(name, 1, token, location, callbacks, 0, 1)
        if not c:
            results[label] = "NULL"
            continue
        # An instance came back: a run and an illegal call (which logs) must not crash without a logger.
        statuses = [
            lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            lib.fmi2EnterInitializationMode(c),
            lib.fmi2ExitInitializationMode(c),
            lib.fmi2DoStep(c, 0.0, 0.005, 1),
            lib.fmi2DoStep(
                c, 5.0, 0.005, 1
            ),  # wrong communication point: fmi2Error, logged to nobody
        ]
        lib.fmi2FreeInstance(c)
        results[label] = statuses
    print(json.dumps(results))


def test_instantiate_with_null_or_missing_arguments_never_crashes(
    fmu_info: FmuInfo,
) -> None:
    resources = (fmu_info.unzip_dir / "resources").as_uri()
    code = (
        "import test_fmu_robustness as t; "
        f"t._instantiate_probe({str(fmu_info.library_path)!r}, {fmu_info.guid!r}, {resources!r})"
    )
    child = run_probe(code, timeout=60)
    assert child.returncode == 0, (
        f"fmi2Instantiate with NULL arguments killed the process (exit {child.returncode}):\n"
        f"{child.stderr[-3000:]}"
    )
    results = json.loads(child.stdout.strip().splitlines()[-1])
    for label in ("NULL instance name", "NULL GUID"):
        assert results[label] == "NULL", (
            f"{label}: fmi2Instantiate must return NULL, got an instance"
        )
    for label, outcome in results.items():
        if outcome != "NULL":
            *run, illegal = outcome
            assert illegal == Status.ERROR, (
                f"{label}: the illegal doStep returned {illegal}"
            )
            # Without a resource location the FMU may refuse to initialize (its defaults live there).
            refused_init = (
                label == "NULL resource location" and Status.ERROR in run[1:3]
            )
            assert refused_init or all(s <= Status.WARNING for s in run), (
                f"{label}: statuses {run}"
            )


def _null_argument_probe(fmu_path: str, unzip_dir: str) -> None:
    """Child process: a live instance, then calls with NULL arrays, NULL strings and short buffers."""
    from fmu_harness import load_fmu_info

    info = load_fmu_info(Path(fmu_path), Path(unzip_dir), extract=False)
    inst = Instance(info)
    inst.initialize()
    run_steps(inst, 3)
    c = ctypes.c_void_p(inst.fmu.component)
    lib = ctypes.CDLL(
        str(info.library_path)
    )  # fresh function objects: fmpy's carry strict argtypes
    null = ctypes.c_void_p(None)
    vr = (ctypes.c_uint * 1)(info.vr("pos.x"))
    svr = (ctypes.c_uint * 1)(info.vr("gains_file"))
    one = (ctypes.c_double * 1)(0.0)
    state = ctypes.c_void_p()
    lib.fmi2GetFMUstate(c, ctypes.byref(state))
    size = ctypes.c_size_t()
    lib.fmi2SerializedFMUstateSize(c, state, ctypes.byref(size))
    short = ctypes.create_string_buffer(max(size.value // 2, 1))
    calls = {
        "fmi2GetReal(vr = NULL, nvr = 5)": lambda: lib.fmi2GetReal(
            c, null, ctypes.c_size_t(5), one
        ),
        "fmi2GetReal(value = NULL)": lambda: lib.fmi2GetReal(
            c, vr, ctypes.c_size_t(1), null
        ),
        "fmi2SetReal(value = NULL)": lambda: lib.fmi2SetReal(
            c, vr, ctypes.c_size_t(1), null
        ),
        "fmi2GetString(value = NULL)": lambda: lib.fmi2GetString(
            c, svr, ctypes.c_size_t(1), null
        ),
        "fmi2GetFMUstate(NULL)": lambda: lib.fmi2GetFMUstate(c, null),
        "fmi2SetFMUstate(NULL)": lambda: lib.fmi2SetFMUstate(c, null),
        "fmi2SerializedFMUstateSize(size = NULL)": lambda: (
            lib.fmi2SerializedFMUstateSize(c, state, null)
        ),
        "fmi2SerializeFMUstate(short buffer)": lambda: lib.fmi2SerializeFMUstate(
            c, state, short, ctypes.c_size_t(len(short))
        ),
        "fmi2DeSerializeFMUstate(bytes = NULL)": lambda: lib.fmi2DeSerializeFMUstate(
            c, null, ctypes.c_size_t(16), ctypes.byref(ctypes.c_void_p())
        ),
        "fmi2SetDebugLogging(categories = NULL, n = 2)": lambda: (
            lib.fmi2SetDebugLogging(c, 1, ctypes.c_size_t(2), null)
        ),
    }
    results: dict[str, int] = {}
    for label, call in calls.items():
        results[label] = int(call())
        inst.reset()  # whatever state the refusal left, start clean for the next one
        inst.initialize()
    lib.fmi2FreeFMUstate(c, ctypes.byref(state))
    rows = run_steps(inst, 3)
    results["usable afterwards"] = int(bool(np.isfinite(rows).all()))
    inst.free()
    print(json.dumps(results))


def test_null_arrays_and_short_buffers_are_errors_never_a_crash(
    fmu_info: FmuInfo,
) -> None:
    code = (
        "import test_fmu_robustness as t; "
        f"t._null_argument_probe({str(fmu_info.fmu_path)!r}, {str(fmu_info.unzip_dir)!r})"
    )
    child = run_probe(code, timeout=60)
    assert child.returncode == 0, (
        f"NULL arguments killed the process (exit {child.returncode}):\n{child.stderr[-3000:]}"
    )
    results = json.loads(child.stdout.strip().splitlines()[-1])
    assert results.pop("usable afterwards") == 1, (
        "the instance was not usable after the refused calls"
    )
    wrong = {
        label: status for label, status in results.items() if status != Status.ERROR
    }
    assert not wrong, f"calls that did not return fmi2Error: {wrong}"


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


def test_each_instance_reads_the_defaults_from_its_own_resources(
    fmu_info: FmuInfo, tmp_path: Path, make_instance: Callable[..., Instance]
) -> None:
    """Two extractions in one process, one with a heavier vehicle in resources/gains/funnel.json: no instance
    may see the other's defaults (nothing is cached per process)."""
    heavy_info = copy_unzipped(fmu_info, tmp_path / "heavy")
    gains_path = heavy_info.unzip_dir / "resources" / "gains" / "funnel.json"
    gains = json.loads(gains_path.read_text(encoding="utf-8"))
    gains["vehicle"]["mass"] = 3.0
    gains_path.write_text(json.dumps(gains), encoding="utf-8")
    nominal, heavy, nominal_again = (
        make_instance(),
        make_instance(info=heavy_info),
        make_instance(),
    )
    for inst in (nominal, heavy, nominal_again):
        inst.initialize()
    assert [i.get_real("vehicle.mass") for i in (nominal, heavy, nominal_again)] == [
        2.025,
        3.0,
        2.025,
    ]
    col = fmu_info.column("u.thrust")
    thrust = [run_steps(i, 5)[-1, col] for i in (nominal, heavy, nominal_again)]
    assert thrust[1] > thrust[0] + 5.0 and thrust[2] == thrust[0], (
        f"u.thrust per instance: {thrust}"
    )
