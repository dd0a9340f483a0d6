"""Profile one mission with pyinstrument and rank the functions by the wall time spent in them."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from pyinstrument import Profiler
from pyinstrument.frame import Frame

from bench.missions import time_run
from sim.run.config import RunConfig


@dataclass(frozen=True)
class Hotspot:
    function: str
    where: str
    self_s: float
    share: float


def _identity(frame: Frame) -> tuple[str, str]:
    where = f"{frame.file_path_short}:{frame.line_no}" if frame.file_path_short else ""
    return (frame.function or "?", where)


def self_times(root: Frame) -> dict[tuple[str, str], float]:
    """Seconds spent in each function itself (not its callees), summed over every call path.

    pyinstrument records a function's own time as a synthetic ``[self]`` child; it is credited to the parent.
    """
    out: dict[tuple[str, str], float] = defaultdict(float)
    stack: list[tuple[Frame, Frame | None]] = [(root, None)]
    while stack:
        frame, parent = stack.pop()
        children = list(frame.children)
        if frame.is_synthetic_leaf and parent is not None:
            out[_identity(parent)] += frame.time
            continue
        own = frame.time - sum(c.time for c in children)
        if own > 0.0:
            out[_identity(frame)] += own
        stack.extend((c, frame) for c in children)
    return out


def profile_run(
    run_id: str, fmu: Path, out_dir: Path, duration: float | None = None, top: int = 12
) -> dict[str, object]:
    """Flies ``run_id`` once under pyinstrument; writes a text and an HTML report; returns the top self times."""
    condition, controller = run_id.split("/")
    kwargs = {} if duration is None else {"duration": duration}
    # ignored by mypy below: duration: a float
    config = RunConfig(condition=condition, controller=controller, **kwargs)  # type: ignore[arg-type]
    profiler = Profiler(interval=0.0005)
    profiler.start()
    sample = time_run(config, fmu, out_dir / "runs")
    profiler.stop()
    session = profiler.last_session
    if session is None:
        raise RuntimeError("pyinstrument recorded no session")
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
        # CPU time well below wall time means the pinned core was shared with other processes.
        "profiled_cpu_s": float(session.cpu_time),
        "timers_while_profiled": {
            "wall_s": sample.wall_s,
            "share_fmu": sample.share("fmu"),
            "share_plant": sample.share("plant"),
            "share_logging": sample.share("logging"),
            "share_master": sample.share("master"),
        },
        "text": str(text_path),
        "html": str(html_path),
        "top_self_time": [h.__dict__ for h in hotspots],
    }
