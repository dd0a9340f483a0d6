"""Per-instance state: 8 instances, each configured differently, stepped from 8 threads match single-instance
runs bit for bit."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
from fmu_harness import SLOWDOWN, assert_bit_identical, initialize, run_steps

from sim.run.fmu_slave import FmuSlave

N_THREADS = 8
N_STEPS = 300
CONTROLLERS = ("funnel", "classical", "baseline")


def _parameters(i: int) -> dict[str, str | float]:
    """Each worker flies its own configuration, so shared (global) configuration would show up too."""
    return {
        "controller": CONTROLLERS[i % len(CONTROLLERS)],
        "vehicle.mass": 2.025 + 0.05 * i,
    }


def test_eight_instances_in_eight_threads_match_a_single_instance(
    make_instance: Callable[..., FmuSlave],
) -> None:
    # The reference: one instance, reset between the runs, each run with its own measurement sequence.
    single = make_instance("single")
    expected: list[np.ndarray] = []
    for seed in range(N_THREADS):
        initialize(single, _parameters(seed))
        expected.append(run_steps(single, N_STEPS, seed=seed))
        single.reset()
    assert not all(np.array_equal(expected[0], e) for e in expected[1:]), (
        "the seeds must give different runs"
    )

    instances = [make_instance(f"worker{i}") for i in range(N_THREADS)]
    for i, inst in enumerate(instances):
        initialize(inst, _parameters(i))
    results: list[np.ndarray | None] = [None] * N_THREADS
    failures: list[BaseException] = []
    start = threading.Barrier(N_THREADS)

    def work(i: int) -> None:
        try:
            start.wait()  # all threads step at the same time
            results[i] = run_steps(instances[i], N_STEPS, seed=i)
        except BaseException as e:
            failures.append(e)

    threads = [
        threading.Thread(target=work, args=(i,), name=f"fmu-{i}")
        for i in range(N_THREADS)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60 * SLOWDOWN)
    assert not any(t.is_alive() for t in threads), "a worker thread hung"
    assert not failures, f"worker failures: {failures!r}"
    for i, got in enumerate(results):
        assert got is not None
        assert_bit_identical(got, expected[i], f"thread {i}")
    for inst in instances:
        assert inst.records, "logging is on: each instance logged its run"
        assert not [r for r in inst.records if r.status >= 3], list(inst.records)
        assert all(r.instance == inst.instance_name for r in inst.records), (
            "a log record reached the wrong instance"
        )
