"""Profile one mission with pyinstrument and rank the functions by the wall time spent in them."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from pyinstrument import Profiler
from pyinstrument.frame import Frame

from bench.missions import time_run
from sim.missions import MissionConfig


@dataclass(frozen=True)
class Hotspot:
    function: str
    where: str
    self_s: float
    share: float


def self_times(root: Frame) -> dict[tuple[str, str], float]:
    """Seconds spent in each function itself (not its callees), summed over every call path."""
    out: dict[tuple[str, str], float] = defaultdict(float)
    stack = [root]
    while stack:
        frame = stack.pop()
        children = list(frame.children)
        own = frame.time - sum(c.time for c in children)
        where = (
            f"{frame.file_path_short}:{frame.line_no}" if frame.file_path_short else ""
        )
        out[(frame.function or "?", where)] += max(own, 0.0)
        stack.extend(children)
    return out


def profile_run(
    run_id: str, fmu: Path, out_dir: Path, duration: float | None = None, top: int = 12
) -> dict[str, object]:
    """Flies ``run_id`` once under pyinstrument; writes a text and an HTML report; returns the top self times."""
    condition, controller = run_id.split("/")
    kwargs = {} if duration is None else {"duration": duration}
    config = MissionConfig(condition=condition, controller=controller, **kwargs)  # type: ignore[arg-type]
    profiler = Profiler(interval=0.0005)
    profiler.start()
    sample = time_run(config, fmu, out_dir / "runs")
    profiler.stop()
    session = profiler.last_session
    root = session.root_frame()
    if root is None:
        raise RuntimeError(f"pyinstrument recorded nothing while flying {run_id}")
    stem = f"profile-{condition}-{controller}"
    out_dir.mkdir(parents=True, exist_ok=True)
    text_path = out_dir / f"{stem}.txt"
    html_path = out_dir / f"{stem}.html"
    text_path.write_text(
        profiler.output_text(unicode=True, color=False, show_all=False)
    )
    html_path.write_text(profiler.output_html())
    total = root.time
    ranked = sorted(self_times(root).items(), key=lambda kv: kv[1], reverse=True)[:top]
    hotspots = [
        Hotspot(function=f, where=w, self_s=s, share=s / total if total > 0 else 0.0)
        for (f, w), s in ranked
    ]
    return {
        "run": run_id,
        "profiled_wall_s": total,
        "timers_while_profiled": {
            "wall_s": sample.wall_s,
            "share_fmu": sample.share("fmu"),
            "share_plant": sample.share("plant"),
            "share_logging": sample.share("logging"),
        },
        "text": str(text_path),
        "html": str(html_path),
        "top_self_time": [h.__dict__ for h in hotspots],
    }
