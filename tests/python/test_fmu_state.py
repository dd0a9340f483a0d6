"""FMU state: get/set and serialize/deserialize continue bit-identically; bad blobs are refused, never a crash."""

from __future__ import annotations

import ctypes
import json
import random
from collections.abc import Callable
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException
from fmu_harness import (
    FmuInfo,
    Instance,
    Status,
    assert_bit_identical,
    bits,
    load_fmu_info,
    run_probe,
    run_steps,
)

WARMUP = 100  # steps before the state is taken, so the adaptive gains and η have moved
HORIZON = 200  # steps compared after the restore
SEED = 5


def test_get_and_set_state_continue_bit_identically(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    instance.initialize()
    run_steps(instance, WARMUP, seed=SEED)
    at_save = instance.outputs()
    state = instance.fmu.getFMUstate()
    first = run_steps(instance, HORIZON, seed=SEED)

    instance.fmu.setFMUstate(state)
    instance.k = WARMUP
    assert (bits(instance.outputs()) == bits(at_save)).all(), (
        "outputs right after fmi2SetFMUstate differ"
    )
    again = run_steps(instance, HORIZON, seed=SEED)
    assert_bit_identical(again, first, fmu_info, "after fmi2SetFMUstate")

    # The same state can be set twice; a second saved state is independent of the first.
    later = instance.fmu.getFMUstate()
    instance.fmu.setFMUstate(state)
    instance.k = WARMUP
    assert_bit_identical(
        run_steps(instance, HORIZON, seed=SEED),
        first,
        fmu_info,
        "second fmi2SetFMUstate",
    )
    instance.fmu.setFMUstate(later)
    instance.k = WARMUP + HORIZON
    assert np.isfinite(run_steps(instance, 10, seed=SEED)).all()
    instance.fmu.freeFMUstate(state)
    instance.fmu.freeFMUstate(later)
    assert not instance.errors(), instance.log_text()


def test_get_state_overwrites_a_given_state(
    instance: Instance, fmu_info: FmuInfo
) -> None:
    """fmi2GetFMUstate with a non-NULL state updates that state in place (FMI 2.0.5 §2.1.8)."""
    instance.initialize()
    run_steps(instance, 10, seed=SEED)
    state = instance.fmu.getFMUstate()
    run_steps(instance, 40, seed=SEED)
    instance.fmu.fmi2GetFMUstate(instance.fmu.component, ctypes.byref(state))
    expected = run_steps(instance, 30, seed=SEED)
    instance.fmu.setFMUstate(state)
    instance.k = 50
    assert_bit_identical(
        run_steps(instance, 30, seed=SEED), expected, fmu_info, "reused fmi2FMUstate"
    )
    instance.fmu.freeFMUstate(state)


def test_serialize_and_deserialize_into_the_same_and_a_new_instance(
    make_instance: Callable[..., Instance], fmu_info: FmuInfo
) -> None:
    source = make_instance()
    source.initialize()
    run_steps(source, WARMUP, seed=SEED)
    at_save = source.outputs()
    state = source.fmu.getFMUstate()
    blob = source.fmu.serializeFMUstate(state)
    source.fmu.freeFMUstate(state)
    assert len(blob) > 0
    first = run_steps(source, HORIZON, seed=SEED)

    restored = source.fmu.deSerializeFMUstate(blob)
    source.fmu.setFMUstate(restored)
    source.fmu.freeFMUstate(restored)
    source.k = WARMUP
    assert_bit_identical(
        run_steps(source, HORIZON, seed=SEED),
        first,
        fmu_info,
        "deserialized, same instance",
    )

    target = make_instance()
    target.initialize()
    run_steps(
        target, 7, seed=9
    )  # a different history that the restore must overwrite completely
    restored = target.fmu.deSerializeFMUstate(blob)
    target.fmu.setFMUstate(restored)
    target.fmu.freeFMUstate(restored)
    target.k = WARMUP
    assert (bits(target.outputs()) == bits(at_save)).all(), (
        "outputs right after the restore differ"
    )
    assert_bit_identical(
        run_steps(target, HORIZON, seed=SEED),
        first,
        fmu_info,
        "deserialized, other instance",
    )

    # Serializing is deterministic: the same state gives the same bytes.
    source.fmu.setFMUstate(again := source.fmu.deSerializeFMUstate(blob))
    assert source.fmu.serializeFMUstate(again) == blob
    source.fmu.freeFMUstate(again)
    assert not source.errors() and not target.errors(), (
        source.log_text() + target.log_text()
    )


def test_a_restored_state_carries_its_configuration(
    make_instance: Callable[..., Instance], fmu_info: FmuInfo
) -> None:
    """A classical, 2.5 kg state restored into a default (funnel) instance, and into a fresh instantiated one,
    flies as the classical 2.5 kg controller: the configuration travels with the state."""
    source = make_instance()
    source.initialize(parameters={"controller": "classical", "vehicle.mass": 2.5})
    run_steps(source, 50, seed=3)
    state = source.fmu.getFMUstate()
    blob = source.fmu.serializeFMUstate(state)
    source.fmu.freeFMUstate(state)
    expected = run_steps(source, 50, seed=3)

    configured = make_instance()
    configured.initialize()
    fresh = make_instance()  # still in Instantiated
    for target, what in (
        (configured, "into a funnel instance"),
        (fresh, "into an instantiated instance"),
    ):
        restored = target.fmu.deSerializeFMUstate(blob)
        target.fmu.setFMUstate(restored)
        target.fmu.freeFMUstate(restored)
        target.k = 50
        assert_bit_identical(run_steps(target, 50, seed=3), expected, fmu_info, what)
        assert target.get_real("vehicle.mass") == 2.5
        assert target.fmu.getInteger([fmu_info.vr("controller")]) == [
            fmu_info.enumeration_items("controller")["classical"]
        ]


# --- bad blobs, in a child process so that a crash is a test failure and not the end of the session -----------


def _corruptions(blob: bytes) -> dict[str, bytes]:
    n = len(blob)
    rng = random.Random(0)
    cases = {
        f"truncated to {k} bytes": blob[:k] for k in sorted({0, 1, 8, n // 2, n - 1})
    }
    for at in sorted({0, 4, 8, 16, n // 2, n - 1}):
        flipped = bytearray(blob)
        flipped[at] ^= 0xA5
        cases[f"byte {at} flipped"] = bytes(flipped)
    cases["header set to 0xFF"] = b"\xff" * min(16, n) + blob[16:]
    cases["trailing garbage"] = blob + b"\x00" * 8
    cases["random bytes"] = bytes(rng.randrange(256) for _ in range(n))
    cases["all zeros"] = bytes(n)
    return cases


def _probe(fmu_path: str, unzip_dir: str) -> None:
    """Child process: refuse each bad blob, then prove the instance still restores a good one."""
    info = load_fmu_info(Path(fmu_path), Path(unzip_dir), extract=False)
    inst = Instance(info)
    inst.initialize()
    run_steps(inst, 50, seed=SEED)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    expected = run_steps(inst, 20, seed=SEED)
    results: dict[str, dict[str, object]] = {}
    for label, bad in _corruptions(blob).items():
        before = len(inst.log)
        status: object
        try:
            leaked = inst.fmu.deSerializeFMUstate(bad)
            status = int(Status.OK)
            inst.fmu.freeFMUstate(leaked)
        except FMICallException as e:
            status = int(e.status)
        except Exception as e:
            status = f"{type(e).__name__}: {e}"
        logged = [str(r) for r in inst.log[before:] if r.status >= Status.ERROR]
        path = "restore"
        try:
            good = inst.fmu.deSerializeFMUstate(blob)
            inst.fmu.setFMUstate(good)
        except FMICallException:
            path = "reset, then restore"
            inst.reset()
            inst.initialize()
            good = inst.fmu.deSerializeFMUstate(blob)
            inst.fmu.setFMUstate(good)
        inst.fmu.freeFMUstate(good)
        inst.k = 50
        same = bool((bits(run_steps(inst, 20, seed=SEED)) == bits(expected)).all())
        results[label] = {
            "status": status,
            "logged": logged,
            "recovery": path,
            "same": same,
        }
    inst.free()
    print(json.dumps(results))


def test_truncated_and_corrupted_blobs_are_refused(fmu_info: FmuInfo) -> None:
    code = f"import test_fmu_state as t; t._probe({str(fmu_info.fmu_path)!r}, {str(fmu_info.unzip_dir)!r})"
    child = run_probe(code, timeout=120)
    assert child.returncode == 0, (
        f"the child process died (exit {child.returncode}) while feeding bad blobs to fmi2DeSerializeFMUstate:\n"
        f"{child.stdout[-2000:]}\n{child.stderr[-4000:]}"
    )
    results = json.loads(child.stdout.strip().splitlines()[-1])
    problems = []
    for label, r in results.items():
        if r["status"] != Status.ERROR:
            got = (
                Status(r["status"]).name
                if isinstance(r["status"], int)
                else r["status"]
            )
            problems.append(
                f"{label}: fmi2DeSerializeFMUstate returned {got}, expected ERROR"
            )
        elif not r["logged"]:
            problems.append(f"{label}: refused without a log message")
        if not r["same"]:
            problems.append(
                f"{label}: the instance did not continue bit-identically from a good blob afterwards"
            )
    assert not problems, "\n".join(problems)
