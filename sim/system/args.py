"""Command-line options of ``python -m sim system`` (argparse only, so that ``python -m sim --help`` stays fast)."""

from __future__ import annotations

import argparse
from pathlib import Path

from sim.run.config import CONDITIONS, DEFAULT_DURATION, DEFAULT_STEP

ENGINES = ("fmpy", "libcosim", "fmpy-gs")
"""fmpy first: libcosim's trajectory is cross-checked against it (both exchange Jacobi-style)."""
JACOBI_ENGINES = ("fmpy", "libcosim")
"""The engines whose exchange holds the thrusts one communication step late (the SSP's ``-jacobi`` variants)."""
SYSTEM_DESCRIPTION = (
    "Fly build/FunnelMRAC-X8.ssp (both FMUs, `make ssp`) in a co-simulation engine and compare the plant "
    "trajectory with sim/run/master.py's run; writes <out>/system/table.md and table.json."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--engine",
        choices=(*ENGINES, "all"),
        default="all",
        help="libcosim (libcosimpy), fmpy (fmpy.ssp, Jacobi exchange like libcosim), fmpy-gs (Gauss-Seidel, "
        "the exchange order of sim/run/master.py), or all (default)",
    )
    p.add_argument(
        "--condition",
        choices=(*CONDITIONS, "paper"),
        default="paper",
        help="nominal or offnominal; paper (default) = both",
    )
    p.add_argument(
        "--controller",
        choices=("funnel", "classical", "paper"),
        default="paper",
        help="funnel or classical (the SSP's runs); paper (default) = both",
    )
    p.add_argument(
        "--compensation",
        choices=("on", "off", "both"),
        default="on",
        help="on (default): the Jacobi engines (libcosim, fmpy) fly the SSP's -jacobi variants, which declare the "
        "exchange's one-step delay as the controller's latency; off: the plain variants, uncompensated; both",
    )
    p.add_argument(
        "--step",
        type=float,
        default=DEFAULT_STEP,
        help=f"communication step, s (default {DEFAULT_STEP}): another one flies the SSP's FMUs in a copy "
        "rewritten for it (the controller ticks and the plant steps at it; a shorter step, a shorter Jacobi delay)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=DEFAULT_DURATION,
        help=f"simulated seconds (default {DEFAULT_DURATION})",
    )
    p.add_argument(
        "--ssp",
        type=Path,
        default=None,
        help="the SSP (default build/FunnelMRAC-X8.ssp, `make ssp`; another airframe's: "
        "build/FunnelMRAC-<name>.ssp, `python -m sim.system.ssp --airframe <name>`)",
    )
    p.add_argument(
        "--airframe",
        default="x8",
        help="the vehicle of the SSP's runs (a name in config/airframes/; default x8)",
    )
    p.add_argument(
        "--out", type=Path, default=Path("results"), help="results directory"
    )
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    p.add_argument(
        "--no-compare",
        action="store_true",
        help="do not fly sim/run/master.py alongside (no differences reported)",
    )


def add_system_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``system`` on the ``python -m sim`` subparsers."""
    p = sub.add_parser(
        "system",
        help="fly the SSP in libcosim / fmpy and compare with the master",
        description=SYSTEM_DESCRIPTION,
    )
    add_arguments(p)
