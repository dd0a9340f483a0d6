"""``python -m sim sweep SPEC``: load and check the spec, skip finished runs, fly the rest, summarise."""

from __future__ import annotations

import logging
from pathlib import Path

from sim.campaign.cluster import ClusterOptions, connect
from sim.campaign.execute import Interrupted, run_tasks
from sim.campaign.spec import Campaign, load_campaign
from sim.campaign.store import RunStore, campaign_dir, writing
from sim.campaign.summary import write_summary

log = logging.getLogger("sim.campaign")


def prepare(
    spec: Path, fmu: Path, out: Path, keep_series: bool
) -> tuple[Campaign, RunStore, bytes]:
    """Everything that can be refused is refused here, before a cluster starts (SpecError / OSError)."""
    fmu_bytes = fmu.read_bytes()
    campaign = load_campaign(spec, fmu_bytes, keep_series)
    store = RunStore(campaign_dir(out, campaign.name))
    store.write_json(
        "spec.json",
        {
            "file": str(spec),
            "document": campaign.document,
            "controllers": campaign.controllers,
            "swept": campaign.swept,
        },
    )
    store.write_json("hashes.json", campaign.hashes())
    return campaign, store, fmu_bytes


def sweep(
    campaign: Campaign,
    store: RunStore,
    fmu_bytes: bytes,
    opts: ClusterOptions,
    progress: bool = True,
    figures: bool = True,
) -> dict[str, object]:
    done = store.finished_ids()
    todo, seen = [], set()
    for t in campaign.tasks:
        if t.run_id not in done and t.run_id not in seen:
            todo.append(t)
            seen.add(t.run_id)
    unique = {t.run_id for t in campaign.tasks}
    log.info(
        "campaign %s: %d distinct runs (%d design tasks), %d already finished, %d to fly -> %s",
        campaign.name, len(unique), len(campaign.tasks), len(unique & done), len(todo), store.dir,
    )  # fmt: skip
    interrupted: Interrupted | None = None
    wall = 0.0
    if todo:
        with connect(opts) as client:
            try:
                outcome = run_tasks(
                    client,
                    todo,
                    fmu_bytes,
                    store.append,
                    progress=progress,
                    desc=campaign.name,
                )
                wall = outcome.wall_time
            except Interrupted as exc:
                interrupted = exc
    ids = {t.run_id for t in campaign.tasks}
    rows = [r for r in store.read().to_pylist() if r["run_id"] in ids]
    with writing(store.dir):
        md, comp = write_summary(
            store.dir, campaign.name, rows, campaign.swept, figures=figures
        )
    if interrupted is not None:
        raise interrupted
    return {"flown": len(todo), "skipped": len(unique & done), "rows": len(rows), "wall_time": wall,
            "summary": str(md), "comparisons": comp}  # fmt: skip
