"""Benchmarks of the funnel MRAC product (issue 5): `python -m bench` writes build/bench.json and prints a table.

Figures, each a median over repeated runs with min and max:

* ``core_step_ns``: one controller tick through the Rust core crate (criterion, ``bench/criterion/core_step.rs``);
* ``c_abi_step_ns``: the same tick through the FMU's C ABI, in-process (``bench/c-abi``, which imports
  the FMU with the ``fmi`` crate); ``c_abi_over_core`` relates the two;
* ``fmpy_step_us``: setReal + doStep + getReal through fmpy's ``FMU2Slave``, as the master does;
* ``plant_step_us``: one 5 ms step of the exudyn plant, nominal and with ropes of 4/10/20/40 elements;
* ``missions``: the four paper runs through the real master, wall time, real-time factor and time shares;
* ``plant_replay``: the off-nominal plant alone replaying the funnel mission's thrusts, interleaved with the
  missions; ``mission_over_bare_plant`` is the median mission ÷ replay wall-time ratio.
"""
