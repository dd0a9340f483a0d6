"""``sweep`` and ``tune`` subcommands of ``python -m sim`` (registered by :func:`register`)."""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable
from pathlib import Path

log = logging.getLogger("sim.campaign")
EXIT_OK, EXIT_SOFTWARE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def _cluster_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "cluster (default: a local cluster, one single-threaded worker process per core)"
    )
    g.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (on 127.0.0.1 only)",
    )
    g.add_argument(
        "--scheduler",
        default=None,
        help="address of a running Dask scheduler, e.g. tls://host:8786",
    )
    g.add_argument(
        "--dashboard",
        action="store_true",
        help="local cluster: serve the dashboard on 127.0.0.1",
    )
    g.add_argument(
        "--tls-ca-file",
        type=Path,
        default=None,
        help="CA certificate for --scheduler over TLS",
    )
    g.add_argument(
        "--tls-cert", type=Path, default=None, help="client certificate (PEM)"
    )
    g.add_argument(
        "--tls-key", type=Path, default=None, help="client private key (PEM)"
    )
    p.add_argument(
        "--fmu",
        type=Path,
        default=None,
        help="controller FMU (default: the campaign airframe's, build/FunnelMRAC.fmu for the X8 (`make fmu`), "
        "build/FunnelMRAC-<name>.fmu otherwise (`make fmu AIRFRAME=<name>`))",
    )


def register(
    sub: argparse._SubParsersAction,
    add_common: Callable[[argparse.ArgumentParser], None],
) -> None:
    sw = sub.add_parser(
        "sweep",
        help="Monte-Carlo / grid campaign on Dask",
        description="Fly every run of a campaign spec (TOML/JSON) on a Dask cluster; rows go to "
        "<out>/campaigns/<name>/runs.parquet as they finish, then summary.md and figures. "
        "Re-running skips finished runs.",
    )
    sw.add_argument(
        "spec", type=Path, help="campaign spec, e.g. config/campaigns/quick.toml"
    )
    sw.add_argument(
        "--keep-series", action="store_true", help="also store every run's time series"
    )
    _cluster_options(sw)
    add_common(sw)
    sw.set_defaults(campaign_main=_sweep_main)
    tu = sub.add_parser(
        "tune",
        help="robust gain tuning (CMA-ES or NSGA-II) on Dask",
        description="Tune gains over a scenario set; writes best gains JSON, history, plots, checkpoint, validation.",
    )
    tu.add_argument(
        "spec", type=Path, help="tuning spec, e.g. config/tuning/quick.toml"
    )
    _cluster_options(tu)
    add_common(tu)
    tu.set_defaults(campaign_main=_tune_main)


# ignored by mypy below: returns ClusterOptions, imported lazily with dask
def _options(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    from sim.campaign.cluster import ClusterOptions

    if (
        not args.verbose
    ):  # a nanny's start/stop chatter is not news; warnings and errors still show
        import distributed  # noqa: F401  (it sets its loggers' levels on import)

        logging.getLogger("distributed").setLevel(logging.WARNING)

    opts = ClusterOptions(
        workers=args.workers,
        scheduler=args.scheduler,
        dashboard=args.dashboard,
        tls_ca_file=args.tls_ca_file,
        tls_cert=args.tls_cert,
        tls_key=args.tls_key,
    )
    opts.check()
    return opts


def _sweep_main(args: argparse.Namespace) -> int:
    from sim.campaign.cluster import SchedulerLost
    from sim.campaign.execute import Interrupted
    from sim.campaign.spec import SpecError, campaign_airframe
    from sim.campaign.store import ResultsNotWritable
    from sim.campaign.sweep import prepare, sweep
    from sim.report.html_page import REPORT_NAME
    from sim.run.fmu_slave import FmuSlave
    from sim.run.master import check_fmu_airframe, default_fmu, make_fmu_command

    try:
        opts = _options(args)
        airframe = campaign_airframe(args.spec)
        args.fmu = args.fmu or default_fmu(airframe)
        if not args.fmu.is_file():
            log.error("%s not found: run `%s`", args.fmu, make_fmu_command(airframe))
            return EXIT_SOFTWARE
        # once per campaign (each worker process reads its copy once more, sim.campaign.worker)
        with FmuSlave(args.fmu, instance_name="interface", validate=False) as fmu:
            check_fmu_airframe(fmu, airframe)
        campaign, store, fmu_bytes = prepare(
            args.spec, args.fmu, args.out, args.keep_series
        )
    except ResultsNotWritable as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_SOFTWARE
    except (SpecError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        res = sweep(campaign, store, fmu_bytes, opts, progress=not args.no_progress)
    except Interrupted as exc:
        log.warning("%s", exc)
        return EXIT_INTERRUPTED
    except (ResultsNotWritable, SchedulerLost) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_SOFTWARE
    comp = res["comparisons"]
    print(
        f"{campaign.name}: {res['flown']} flown, {res['skipped']} skipped, {res['rows']} rows -> {store.parts}"
    )
    print(f"summary: {res['summary']}")
    print(f"report: {Path(str(res['summary'])).with_name(REPORT_NAME)}")
    print(
        # ignored by mypy below: the summary's comparisons are a JSON mapping
        f"funnel < classical on RMS ‖e‖: {comp['funnel_beats_classical_rms']}/{comp['pairs_both_completed']}; "  # type: ignore[index]
        f"C5 held: {comp['c5_held']}/{comp['funnel_runs']}; "  # type: ignore[index]  # as above
        f"plant failures: {comp['plant_failures']}"  # type: ignore[index]  # as above
    )
    return EXIT_OK


def _tune_main(args: argparse.Namespace) -> int:
    from sim.campaign.execute import Interrupted
    from sim.campaign.spec import SpecError
    from sim.campaign.tune import load_tuning, tune
    from sim.report.html_page import REPORT_NAME

    try:
        opts = _options(args)
        args.fmu = args.fmu or Path("build/FunnelMRAC.fmu")
        if not args.fmu.is_file():
            log.error("%s not found: run `make fmu`", args.fmu)
            return EXIT_SOFTWARE
        fmu_bytes = args.fmu.read_bytes()
        job = load_tuning(args.spec, fmu_bytes)
    except (SpecError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        res = tune(job, args.out, opts, fmu_bytes, progress=not args.no_progress)
    except SpecError as exc:  # a checkpoint from another spec
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Interrupted as exc:
        log.warning("%s (the checkpoint of the last finished generation is kept)", exc)
        return EXIT_INTERRUPTED
    print(f"best gains: {res['best_gains']}")
    print(f"summary: {res['summary']}")
    print(f"report: {Path(res['summary']).with_name(REPORT_NAME)}")
    return EXIT_OK
