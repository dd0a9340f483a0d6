"""Campaigns: Monte-Carlo robustness sweeps and a robust gain tuner, flown on Dask (``python -m sim sweep|tune``).

Modules: :mod:`.scenario` (the validated run model), :mod:`.wind` (Dryden gusts), :mod:`.hooks` (sensor, actuator
and plant models handed to :func:`sim.run.master.run_mission`), :mod:`.spec` (campaign files and designs),
:mod:`.worker` (one task = one run, per-process FMU cache), :mod:`.store` (Parquet parts), :mod:`.cluster`
(LocalCluster on loopback, remote scheduler, TLS), :mod:`.execute` (submit, collect, resume), :mod:`.summary`
(summary.md and figures), :mod:`.gains` and :mod:`.tune` (the tuner), :mod:`.cli` (argument parsing).
"""
