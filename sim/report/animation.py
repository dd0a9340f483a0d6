"""``python -m sim animate RUN``: a run as a video (MP4, H.264 by Debian's ffmpeg through matplotlib's writer;
optionally a GIF made from it).

Left, in 3-D: the vehicle drawn from its airframe file (an arm from the COM to every motor, each rotor a disc
coloured by its applied thrust within [thrust_min, thrust_max], red while its *requested* thrust is outside that
band), the rope as a polyline through its nodes (the run's rope series, :mod:`sim.run.rope_series`) and the ball, the
user (reference) path and the path flown so far, and the time. Right: the funnel, eᵀMe against the diameter
η_max − η² (Fig. 7's quantities), and every motor's thrust against the band (Fig. 5's), each with a cursor at the
frame's time. How a frame is drawn: :mod:`sim.report.animation_scene` (matplotlib, imported only to render).

Frames are real time by default: frame f shows the last logged step at or before t = f · speed / fps.

Beyond the paper: it has no figure of this kind, and the paper's behaviour is untouched by it.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from sim.plant.airframe import Airframe, AirframeError, load_airframe
from sim.report.results import FloatArray, ReportError, RunData, read_run, thrust_band
from sim.run.rope_series import RopeSeries, RopeSeriesError, series_path
from sim.run.rope_series import read as read_rope

Camera = Literal["follow", "fixed"]
CAMERAS: tuple[Camera, ...] = ("follow", "fixed")
DEFAULT_FPS = 30
GIF_FPS = 15
GIF_WIDTH = 640


class AnimationError(RuntimeError):
    """The run cannot be animated (names what is missing and what to do)."""


@dataclass(frozen=True)
class AnimationOptions:
    fps: int = DEFAULT_FPS
    speed: float = 1.0
    """Simulated seconds per second of video."""
    camera: Camera = "follow"
    gif: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 240):
            raise ValueError(f"fps must be an integer in [1, 240], got {self.fps!r}")
        if not (math.isfinite(self.speed) and self.speed > 0.0):
            raise ValueError(f"speed must be a finite number > 0, got {self.speed!r}")
        if self.camera not in CAMERAS:
            raise ValueError(
                f"camera must be one of {', '.join(CAMERAS)}, got {self.camera!r}"
            )


def default_output(csv_path: Path) -> Path:
    """The MP4 beside the run's CSV: ``results/offnominal/funnel.csv`` → ``results/offnominal/funnel.mp4``."""
    return csv_path.with_suffix(".mp4")


def run_csv(run: Path) -> Path:
    """A run's CSV from what the user named: the CSV itself, or a directory holding exactly one run."""
    if run.is_dir():
        found = sorted(p for p in run.glob("*.csv") if p.with_suffix(".json").is_file())
        if len(found) == 1:
            return found[0]
        if not found:
            raise AnimationError(
                f"{run}/ holds no run (a <controller>.csv with its .json); name a run's CSV, e.g. "
                "results/offnominal/funnel.csv"
            )
        raise AnimationError(
            f"{run}/ holds {len(found)} runs ({', '.join(p.name for p in found)}); name one, e.g. "
            f"{found[0]}"
        )
    if not run.is_file():
        raise AnimationError(
            f"{run}: no such run; fly it first (`python -m sim all`) or name a run's CSV, e.g. "
            "results/offnominal/funnel.csv"
        )
    return run


def frame_times(t_end: float, fps: int, speed: float) -> NDArray[np.float64]:
    """Simulated time of every frame: 0, speed/fps, … up to the last logged time."""
    n = math.floor(t_end * fps / speed + 1e-9) + 1
    return np.arange(n, dtype=np.float64) * (speed / fps)


def quaternion_matrices(q: FloatArray) -> NDArray[np.float64]:
    """(n, 3, 3) body FRD → NED rotation matrices of (n, 4) unit quaternions (w, x, y, z), normalised first."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )  # fmt: skip


@dataclass(frozen=True)
class Flight:
    """What the animation reads of a run, as arrays indexed by logged row."""

    run: RunData
    airframe: Airframe
    band: tuple[float, float]
    time: FloatArray
    com: NDArray[np.float64]
    """(n, 3) NED."""
    marker: NDArray[np.float64]
    rotation: NDArray[np.float64]
    """(n, 3, 3) body → NED."""
    user: NDArray[np.float64] | None
    ball: NDArray[np.float64] | None
    rope: RopeSeries | None
    applied: NDArray[np.float64]
    """(n, motors) N."""
    requested: NDArray[np.float64]

    @property
    def t_end(self) -> float:
        return float(self.time[-1])

    def row(self, t: float) -> int:
        """The last logged row at or before ``t``."""
        return max(0, int(np.searchsorted(self.time, t, side="right")) - 1)


def _vec(run: RunData, prefix: str) -> NDArray[np.float64] | None:
    names = [f"{prefix}.{a}" for a in "xyz"]
    if not all(run.has(n) for n in names):
        return None
    v = np.column_stack([run.col(n) for n in names])
    return v if np.isfinite(v).any() else None


def load_flight(csv_path: Path) -> Flight:
    """The run at ``csv_path`` with its airframe and (offnominal) rope series; :class:`AnimationError` if unusable."""
    try:
        run = read_run(csv_path)
        af = load_airframe(run.airframe)
        band = thrust_band(af)
    except (ReportError, AirframeError) as exc:
        raise AnimationError(str(exc)) from None
    state = ["time", *(f"plant.{v}.{a}" for v in ("pos", "com") for a in "xyz"),
             *(f"plant.quat.{c}" for c in "wxyz")]  # fmt: skip
    absent = [c for c in state if not run.has(c)]
    if absent:
        raise AnimationError(
            f"{csv_path} is not a master CSV: no {', '.join(absent[:3])}…"
        )
    # the rows where the vehicle's state was logged (a diverged run's last row may be NaN)
    ok = np.logical_and.reduce([np.isfinite(run.col(c)) for c in state])
    if not ok.any():
        raise AnimationError(
            f"{csv_path} has no row with the vehicle's position, COM and attitude"
        )
    n = af.n_motors
    missing = [
        c
        for i in range(1, n + 1)
        for c in (f"motor.thrust[{i}]", f"motor.requested[{i}]")
        if not run.has(c)
    ]
    if missing:
        raise AnimationError(
            f"{csv_path} lacks {', '.join(missing[:3])}… for the {n} motors of airframe {af.name!r}"
        )

    def cols(prefix: str) -> NDArray[np.float64]:
        return np.column_stack([run.col(f"{prefix}[{i}]")[ok] for i in range(1, n + 1)])

    quat = np.column_stack([run.col(f"plant.quat.{c}")[ok] for c in "wxyz"])
    com = np.column_stack([run.col(f"plant.com.{a}") for a in "xyz"])
    marker = np.column_stack([run.col(f"plant.pos.{a}") for a in "xyz"])
    user, ball = _vec(run, "user.pos"), _vec(run, "plant.ball")
    rope = None
    rope_file = series_path(csv_path)
    if ball is not None:
        if not rope_file.is_file():
            raise AnimationError(
                f"{csv_path} is a run with a payload but has no rope series {rope_file.name} beside it: "
                f"fly it again with `python -m sim run` (which writes it)"
            )
        try:
            rope = read_rope(rope_file)
        except RopeSeriesError as exc:
            raise AnimationError(str(exc)) from None
        if rope.time.shape[0] != run.time.shape[0]:
            raise AnimationError(
                f"{rope_file} has {rope.time.shape[0]} rows but {csv_path} {run.time.shape[0]}: they are of "
                "different flights; fly the run again"
            )
        rope = RopeSeries(rope.time[ok], rope.nodes[ok])
    return Flight(
        run=run,
        airframe=af,
        band=band,
        time=run.time[ok],
        com=com[ok],
        marker=marker[ok],
        rotation=quaternion_matrices(quat),
        user=None if user is None else user[ok],
        ball=None if ball is None else ball[ok],
        rope=rope,
        applied=cols("motor.thrust"),
        requested=cols("motor.requested"),
    )


def _ffmpeg() -> str:
    exe = shutil.which("ffmpeg")
    if exe is None:
        raise AnimationError(
            "ffmpeg not found: install Debian's ffmpeg (`make debs`, or apt-get install ffmpeg)"
        )
    return exe


def render(
    csv_path: Path, out: Path, options: AnimationOptions = AnimationOptions()
) -> list[Path]:
    """Render the run at ``csv_path`` to ``out`` (MP4), and ``out`` with ``.gif`` when asked; returns the files."""
    import matplotlib
    from matplotlib import animation

    from sim.report.animation_scene import FRAME_DPI, Scene

    exe = _ffmpeg()
    if out.suffix.lower() != ".mp4":
        raise AnimationError(
            f"{out}: the animation is written as .mp4 (add --gif for a GIF beside it)"
        )
    flight = load_flight(csv_path)
    times = frame_times(flight.t_end, options.fps, options.speed)
    out.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.rcParams["animation.ffmpeg_path"] = exe
    writer = animation.FFMpegWriter(
        fps=options.fps,
        codec="h264",
        extra_args=["-pix_fmt", "yuv420p", "-movflags", "+faststart", "-crf", "23"],
    )
    scene = Scene(flight, options)
    tmp = out.with_name(f".{out.stem}.tmp.mp4")
    try:
        with writer.saving(scene.fig, str(tmp), dpi=FRAME_DPI):
            for t in tqdm(times, desc=f"animate {flight.run.run_id}", unit="frame",
                          disable=not options.progress, leave=False):  # fmt: skip
                scene.draw(float(t))
                writer.grab_frame()
        tmp.replace(out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        scene.close()
    written = [out]
    if options.gif:
        written.append(to_gif(out, exe))
    return written


def to_gif(mp4: Path, exe: str) -> Path:
    """The MP4 as a GIF beside it (GIF_FPS frames/s, GIF_WIDTH px wide, one palette for the whole clip)."""
    gif = mp4.with_suffix(".gif")
    graph = f"fps={GIF_FPS},scale={GIF_WIDTH}:-1:flags=lanczos,split[a][b];[a]palettegen[p];[b][p]paletteuse"
    proc = subprocess.run(
        [exe, "-loglevel", "error", "-y", "-i", str(mp4), "-vf", graph, str(gif)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    if proc.returncode != 0:
        raise AnimationError(f"ffmpeg could not make {gif}: {proc.stderr.strip()}")
    return gif


def video_duration(path: Path) -> float:
    """Seconds of video in an MP4 (ffprobe), for tests and the report."""
    exe = shutil.which("ffprobe")
    if exe is None:
        raise AnimationError("ffprobe not found: install Debian's ffmpeg")
    proc = subprocess.run(
        [exe, "-v", "error", "-show_entries", "format=duration", "-of", "csv=p=0", str(path)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return float(proc.stdout.strip())


def frames_at(csv_path: Path, times: Sequence[float], out_dir: Path,
              options: AnimationOptions = AnimationOptions()) -> list[Path]:  # fmt: skip
    """Single frames of the animation as PNGs (``<stem>_t<time>s.png``), exactly as the video draws them."""
    from sim.report.animation_scene import FRAME_DPI, Scene

    flight = load_flight(csv_path)
    scene = Scene(flight, options)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    try:
        for t in times:
            scene.draw(float(t))
            p = out_dir / f"{csv_path.stem}_t{t:g}s.png"
            scene.fig.savefig(p, dpi=FRAME_DPI)
            paths.append(p)
    finally:
        scene.close()
    return paths
