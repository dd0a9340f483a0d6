"""``python -m sim``: fly one run, all six runs + the report, only the report, or animate a run.

Exit status: 0 when every requested run was flown (a run whose plant diverged, or a claim that does not hold, is a
finding reported in the summary, not a failure); 1 when a run could not be done for a software reason (no FMU, an
FMU call failing, a file that cannot be written); 2 for bad command-line input; 3 for ``run`` when that single run
diverged (its partial log is written).
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sim.plant.airframe import DEFAULT_AIRFRAME, known_airframes
from sim.run.config import (
    ALL_RUNS,
    CONDITIONS,
    CONTROLLERS,
    DEFAULT_DURATION,
    DEFAULT_ROPE_ELEMENTS,
    DEFAULT_STEP,
    YAW_REFERENCES,
    Condition,
    ControllerName,
    RunConfig,
)

if TYPE_CHECKING:
    from sim.run.fmu_slave import FmuSlave

EXIT_OK = 0
EXIT_SOFTWARE = 1
EXIT_USAGE = 2
EXIT_DIVERGED = 3

log = logging.getLogger("sim")


def _positive_float(name: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a number, got {text!r}"
            ) from None
        if not value > 0.0 or value == float("inf"):
            raise argparse.ArgumentTypeError(
                f"{name} must be a finite number > 0, got {text!r}"
            )
        return value

    parse.__name__ = name  # argparse names the type in its messages
    return parse


def _positive_int(name: str) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer, got {text!r}"
            ) from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {text!r}")
        return value

    parse.__name__ = name
    return parse


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--duration",
        type=_positive_float("duration"),
        default=DEFAULT_DURATION,
        help=f"simulated seconds (default {DEFAULT_DURATION}, the paper's horizon)",
    )
    p.add_argument(
        "--step",
        type=_positive_float("step"),
        default=DEFAULT_STEP,
        help=f"communication step in s, one controller tick each (default {DEFAULT_STEP} = 200 Hz)",
    )
    p.add_argument(
        "--rope-elements",
        type=_positive_int("rope-elements"),
        default=DEFAULT_ROPE_ELEMENTS,
        help=f"ANCF cable elements of the off-nominal rope (default {DEFAULT_ROPE_ELEMENTS})",
    )
    p.add_argument(
        "--substeps",
        type=_positive_int("substeps"),
        default=1,
        help="plant solver steps per communication step, thrust held (default 1)",
    )
    p.add_argument(
        "--yaw-reference",
        choices=YAW_REFERENCES,
        default="smooth",
        help="the FMU's yaw_reference: 'smooth' (default, C² from the initial yaw) or 'tangent_step' "
        "(the reference simulator's step at take-off)",
    )
    p.add_argument(
        "--airframe",
        type=_airframe,
        default=DEFAULT_AIRFRAME,
        help=f"the vehicle: a name in config/airframes/ ({', '.join(known_airframes())}) or the path of an "
        f"airframe file (default {DEFAULT_AIRFRAME}); the plant is built from it",
    )
    p.add_argument(
        "--fmu",
        type=Path,
        default=None,
        help="controller FMU (default: the airframe's, build/FunnelMRAC.fmu for the X8 (`make fmu`), "
        "build/FunnelMRAC-<name>.fmu otherwise (`make fmu AIRFRAME=<name>`))",
    )
    _add_common(p, out_default=None)


def _airframe(text: str) -> str:
    from sim.plant.airframe import AirframeError, load_airframe

    try:
        load_airframe(text)
    except AirframeError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def results_dir(airframe: str) -> Path:
    """results/ for the X8 (the paper's experiment), results/<name>/ for any other airframe."""
    from sim.plant.airframe import load_airframe

    name = load_airframe(airframe).name
    return Path("results") if name == DEFAULT_AIRFRAME else Path("results") / name


def _add_common(
    p: argparse.ArgumentParser, out_default: Path | None = Path("results")
) -> None:
    p.add_argument(
        "--out",
        type=Path,
        default=out_default,
        help="results directory (default results/; results/<airframe>/ for an airframe other than the X8)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="debug logging (FMU messages included)",
    )


def build_parser() -> argparse.ArgumentParser:
    # the console script names itself; everything else (python -m sim, tests) is the module
    prog = "funnel-sim" if Path(sys.argv[0]).name == "funnel-sim" else "python -m sim"
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Fly the FunnelMRAC FMU on the exudyn plant of an airframe (default the X8) and report the "
        "paper's experiment.",
        epilog="Exit status: 0 done (failing claims are findings), 1 software failure, 2 bad input, "
        "3 (run) the run diverged.",
    )
    sub = parser.add_subparsers(
        dest="command", metavar="{run,all,report,animate}", required=True
    )
    run = sub.add_parser(
        "run",
        help="fly one condition × controller",
        description="Fly one run; writes <out>/<condition>/<controller>.csv and .json.",
    )
    run.add_argument(
        "--condition",
        choices=CONDITIONS,
        required=True,
        help="nominal: the vehicle alone; offnominal: + rope and ball",
    )
    run.add_argument(
        "--controller",
        choices=CONTROLLERS,
        required=True,
        help="funnel, classical or baseline",
    )
    _add_run_options(run)
    every = sub.add_parser(
        "all",
        help="the six runs, then the report",
        description="Fly nominal and offnominal × funnel, classical, baseline, then write the report.",
    )
    _add_run_options(every)
    _add_animation_option(every)
    rep = sub.add_parser(
        "report",
        help="figures, summary and report.html from existing runs",
        description="Recompute metrics and claims from <out>/*/*.csv; write figures, summary and the "
        "self-contained <out>/report.html (with the off-nominal funnel animation).",
    )
    _add_common(rep)
    _add_animation_option(rep)
    _add_animate_parser(sub)
    from sim.system.args import add_system_parser  # issue 13: the SSP in FMI engines

    add_system_parser(sub)
    from sim.campaign.cli import register as register_campaigns

    register_campaigns(sub, _add_common)
    return parser


def _add_animation_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--no-animation",
        action="store_true",
        help="do not render the off-nominal funnel animation for report.html (one already rendered for "
        "the same flight is still embedded)",
    )


def _add_animate_parser(sub: argparse._SubParsersAction) -> None:
    from sim.report.animation import CAMERAS, DEFAULT_FPS

    an = sub.add_parser(
        "animate",
        help="a run as a video: vehicle, rope and ball, funnel and thrusts",
        description="Render a run as an MP4 (H.264, ffmpeg): the vehicle from its airframe file with each rotor "
        "coloured by its thrust in the band (red while the request is outside it), the rope and the ball, the "
        "user and flown paths; beside it the funnel and the thrusts with a moving cursor.",
    )
    an.add_argument(
        "run",
        type=Path,
        help="the run's CSV (e.g. results/offnominal/funnel.csv) or a directory holding one run",
    )
    an.add_argument(
        "--out",
        type=Path,
        default=None,
        help="the MP4 to write (default: beside the CSV, <controller>.mp4)",
    )
    an.add_argument(
        "--fps",
        type=_positive_int("fps"),
        default=DEFAULT_FPS,
        help=f"frames per second of video (default {DEFAULT_FPS})",
    )
    an.add_argument(
        "--speed",
        type=_positive_float("speed"),
        default=1.0,
        help="simulated seconds per second of video (default 1 = real time)",
    )
    an.add_argument(
        "--camera",
        choices=CAMERAS,
        default="follow",
        help="follow: a box around the vehicle (default); fixed: the whole mission",
    )
    an.add_argument(
        "--gif",
        action="store_true",
        help="also a GIF beside the MP4 (smaller, 15 frames/s)",
    )
    an.add_argument("--no-progress", action="store_true", help="no progress bar")
    an.add_argument("-v", "--verbose", action="store_true", help="debug logging")


def _animate(args: argparse.Namespace) -> int:
    from sim.report.animation import (
        AnimationError,
        AnimationOptions,
        default_output,
        render,
        run_csv,
    )

    try:
        csv_path = run_csv(args.run)
        options = AnimationOptions(
            fps=args.fps,
            speed=args.speed,
            camera=args.camera,
            gif=args.gif,
            progress=not args.no_progress and sys.stderr.isatty(),
        )
    except (AnimationError, ValueError) as exc:
        log.error("%s", exc)
        return EXIT_USAGE
    try:
        written = render(csv_path, args.out or default_output(csv_path), options)
    except (AnimationError, OSError) as exc:
        log.error("animation failed: %s", exc)
        return EXIT_SOFTWARE
    print(f"animation: {', '.join(str(p) for p in written)}")
    return EXIT_OK


def _configure_logging(verbose: bool) -> None:
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    # matplotlib and PIL are chatty at DEBUG and say nothing about our runs
    for name in ("matplotlib", "PIL"):
        logging.getLogger(name).setLevel(logging.WARNING)


def _config(
    args: argparse.Namespace, condition: Condition, controller: ControllerName
) -> RunConfig:
    return RunConfig(
        airframe=args.airframe,
        condition=condition,
        controller=controller,
        yaw_reference=args.yaw_reference,
        duration=args.duration,
        step=args.step,
        rope_elements=args.rope_elements,
        substeps=args.substeps,
    )


def _fly(args: argparse.Namespace, config: RunConfig, fmu: FmuSlave) -> int:
    """One run, an instance of ``fmu`` (the archive read once for every run); returns an exit status. Imports the
    plant lazily so that ``--help`` stays fast."""
    from sim.run.fmu_slave import FmuError, FmuNotFoundError
    from sim.run.master import FmuAirframeMismatch, SimulationDiverged, run_mission

    try:
        result = run_mission(
            config,
            fmu_path=args.fmu,
            out_dir=args.out,
            progress=not args.no_progress,
            fmu_logging="all" if args.verbose else "warnings",
            slave_factory=lambda _path, name: fmu.sibling(name),
            rope_series=True,  # for `python -m sim animate`; the CSV is the same without it
        )
    except SimulationDiverged as exc:
        log.warning("%s", exc)
        return EXIT_SOFTWARE if exc.is_software else EXIT_DIVERGED
    except (FmuNotFoundError, FmuError, FmuAirframeMismatch, OSError) as exc:
        log.error("%s could not be flown: %s", config.run_id, exc)
        return EXIT_SOFTWARE
    rec = result.record
    log.info(
        "%s: %d steps, wall %.2f s (real-time factor %.1f) -> %s",
        config.run_id,
        rec.steps_completed,
        result.timers.total,
        rec.real_time_factor,
        result.csv_path,
    )
    return EXIT_OK


def _report(out: Path, animate: bool = True, progress: bool = False) -> int:
    from sim.report.build import build_report
    from sim.report.html_page import PageError
    from sim.report.results import ReportError

    try:
        rep = build_report(out, html=True, animate=animate, progress=progress)
    except (ReportError, PageError, OSError) as exc:
        log.error("report failed: %s", exc)
        return EXIT_SOFTWARE
    verdicts = ", ".join(
        f"{k} {'holds' if c.holds else 'does NOT hold'}"
        for k, c in rep.summary.claims.items()
    )
    print(f"summary: {rep.summary_json} and {rep.summary_md}")
    print(
        f"figures: {rep.figures[0].parent}/ ({', '.join(p.name for p in rep.figures)})"
    )
    print(f"claims: {verdicts}")
    if rep.animation is not None:
        print(f"animation: {rep.animation}")
    elif rep.animation_problem is not None:
        log.warning("no animation in the report: %s", rep.animation_problem)
    print(f"report: {rep.html}")
    return EXIT_OK


def _progress(args: argparse.Namespace) -> bool:
    return not args.no_progress and sys.stderr.isatty()


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _configure_logging(args.verbose)
    if hasattr(args, "campaign_main"):  # sweep, tune (sim.campaign.cli)
        return int(args.campaign_main(args))
    if args.command == "report":
        return _report(args.out, not args.no_animation, _progress(args))
    if args.command == "animate":
        return _animate(args)
    if args.command == "system":
        from sim.system.engines import run as run_system

        return run_system(args)
    from sim.run.fmu_slave import FmuError, FmuSlave
    from sim.run.master import (
        FmuAirframeMismatch,
        check_fmu_airframe,
        default_fmu,
        make_fmu_command,
    )

    args.fmu = args.fmu or default_fmu(args.airframe)
    args.out = args.out or results_dir(args.airframe)
    # once, before any run: the FMU is there and built for this airframe's motor count
    if not args.fmu.is_file():
        log.error(
            "%s not found: build the controller FMU of airframe %r with `%s`",
            args.fmu,
            args.airframe,
            make_fmu_command(args.airframe),
        )
        return EXIT_SOFTWARE
    try:
        if args.command == "run":
            configs = [_config(args, args.condition, args.controller)]
        else:
            configs = [_config(args, c, k) for c, k in ALL_RUNS]
    except ValueError as exc:  # e.g. a duration shorter than one step
        parser.error(str(exc))
    try:
        fmu = FmuSlave(args.fmu, instance_name="interface")
    except (FmuError, OSError) as exc:
        log.error("%s cannot be read: %s", args.fmu, exc)
        return EXIT_SOFTWARE
    with fmu:
        try:
            check_fmu_airframe(fmu, args.airframe)
        except FmuAirframeMismatch as exc:
            log.error("%s", exc)
            return EXIT_SOFTWARE
        if args.command == "run":
            return _fly(args, configs[0], fmu)
        statuses = [_fly(args, c, fmu) for c in configs]
    software = [
        c.run_id for c, s in zip(configs, statuses, strict=True) if s == EXIT_SOFTWARE
    ]
    rep = _report(args.out, not args.no_animation, _progress(args))
    if software:
        log.error("runs that could not be done: %s", ", ".join(software))
        return EXIT_SOFTWARE
    return rep


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
