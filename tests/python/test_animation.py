"""``python -m sim animate``: the rope series beside the CSV (which it leaves byte for byte as it was), the MP4 of
an X8 and of a quad flight, its frames, and bad input named. Short flights (0.5 s): ≈ 15 s in all."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import cast

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba

from sim import cli
from sim.report.animation import (
    AnimationOptions,
    frame_times,
    frames_at,
    load_flight,
    quaternion_matrices,
    video_duration,
)
from sim.report.animation_scene import OUT_OF_BAND, Scene
from sim.run.config import RunConfig
from sim.run.master import default_fmu, run_mission
from sim.run.rope_series import read as read_rope
from sim.run.rope_series import series_path

REPO = Path(__file__).resolve().parents[2]


def _fmu(airframe: str) -> Path:
    path = REPO / default_fmu(airframe)
    if not path.is_file():
        pytest.fail(
            f"{path} is missing: run `make fmu` / `make fmu-quad`", pytrace=False
        )
    return path


def _fly(
    out: Path, airframe: str = "x8", duration: float = 0.5, rope: bool = True
) -> Path:
    config = RunConfig(
        condition="offnominal",
        controller="funnel",
        airframe=airframe,
        duration=duration,
    )
    r = run_mission(
        config, fmu_path=_fmu(airframe), out_dir=out, progress=False, rope_series=rope
    )
    assert not r.diverged
    return r.csv_path


@pytest.fixture(scope="module")
def x8_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _fly(tmp_path_factory.mktemp("x8"))


def test_the_rope_series_leaves_the_csv_as_it_was(x8_run: Path, tmp_path: Path) -> None:
    without = _fly(tmp_path, rope=False)
    assert without.read_bytes() == x8_run.read_bytes()
    assert not series_path(without).exists()


def test_the_rope_series_is_the_rope_of_the_logged_steps(x8_run: Path) -> None:
    rope = read_rope(series_path(x8_run))
    flight = load_flight(x8_run)
    assert rope.n_nodes == 11  # 10 elements
    np.testing.assert_allclose(
        rope.time, flight.time, rtol=0, atol=1e-12
    )  # the CSV's are %.10g
    assert flight.rope is not None and flight.ball is not None
    # node 0 is pinned to the vehicle: it moves with it, the rope's length from it to the end node stays ≈ 0.115 m
    moved = np.linalg.norm(rope.nodes[-1, 0] - rope.nodes[0, 0])
    assert moved > 0.05, moved
    seg = np.linalg.norm(np.diff(rope.nodes, axis=1), axis=2).sum(axis=1)
    assert np.allclose(seg, 0.115, rtol=2e-3), (seg.min(), seg.max())
    # the ball hangs below the end node by its radius (NED z down), at every step
    gap = np.linalg.norm(flight.ball - rope.nodes[:, -1], axis=1)
    assert np.allclose(gap, 0.0254, atol=2e-4), (gap.min(), gap.max())


def test_animate_writes_a_real_time_mp4_and_a_gif(
    x8_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = x8_run.with_name("clip.mp4")
    assert (
        cli.main(["animate", str(x8_run), "--out", str(out), "--gif", "--no-progress"])
        == cli.EXIT_OK
    )
    assert str(out) in capsys.readouterr().out
    frames = frame_times(0.495, 30, 1.0)
    assert frames.size == 15
    assert video_duration(out) == pytest.approx(frames.size / 30, abs=1e-3)
    assert out.with_suffix(".gif").stat().st_size > 10_000
    # --speed 4 at 10 frames/s: a frame every 0.4 simulated seconds
    fast = x8_run.with_name("fast.mp4")
    args = ["animate", str(x8_run), "--out", str(fast), "--speed", "4", "--fps", "10"]
    assert cli.main([*args, "--camera", "fixed", "--no-progress"]) == cli.EXIT_OK
    assert frame_times(0.495, 10, 4.0).tolist() == [0.0, 0.4]
    assert video_duration(fast) == pytest.approx(2 / 10, abs=1e-3)


def _red_pixels(scene: Scene) -> int:
    """Pixels of the 3-D view (left of the panels) in the out-of-band red, as the frame is drawn."""
    canvas = cast(FigureCanvasAgg, scene.fig.canvas)
    canvas.draw()
    rgba = (
        np.asarray(canvas.buffer_rgba())[
            :, : int(0.55 * canvas.get_width_height()[0]), :3
        ]
        / 255.0
    )
    r, g, b = (to_rgba(OUT_OF_BAND)[i] for i in range(3))
    near = (
        (abs(rgba[..., 0] - r) < 0.12)
        & (abs(rgba[..., 1] - g) < 0.12)
        & (abs(rgba[..., 2] - b) < 0.12)
    )
    return int(near.sum())


def test_a_rotor_whose_request_left_the_band_is_red(x8_run: Path) -> None:
    flight = load_flight(x8_run)
    lo, hi = flight.band
    k = 10
    assert ((flight.requested[k] >= lo) & (flight.requested[k] <= hi)).all()
    scene = Scene(flight, AnimationOptions(progress=False))
    try:
        scene.draw(float(flight.time[k]))
        assert _red_pixels(scene) == 0
        flight.requested[k, 2] = hi + 3.0  # motor 3 asks for more than it may
        scene.draw(float(flight.time[k]))
        assert _red_pixels(scene) > 200  # one rotor disc, seen at a slant
    finally:
        scene.close()


def test_the_quad_is_animated_with_its_four_rotors(tmp_path: Path) -> None:
    csv = _fly(tmp_path, airframe="quad", duration=0.3)
    assert cli.main(["animate", str(csv.parent), "--no-progress"]) == cli.EXIT_OK
    assert video_duration(csv.with_suffix(".mp4")) == pytest.approx(0.3, abs=0.05)
    (png,) = frames_at(csv, [0.2], tmp_path / "frames")
    assert png.stat().st_size > 20_000
    flight = load_flight(csv)
    assert flight.airframe.n_motors == 4 and flight.applied.shape[1] == 4


def test_bad_runs_are_named(
    x8_run: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    assert cli.main(["animate", str(tmp_path / "nothing.csv")]) == cli.EXIT_USAGE
    assert "no such run" in caplog.text
    two = tmp_path / "two"
    two.mkdir()
    for name in ("funnel", "classical"):
        for suffix in (".csv", ".json"):
            shutil.copy(x8_run.with_suffix(suffix), two / f"{name}{suffix}")
    assert cli.main(["animate", str(two)]) == cli.EXIT_USAGE
    assert "holds 2 runs (classical.csv, funnel.csv); name one" in caplog.text
    (two / "classical.csv").unlink()
    assert cli.main(["animate", str(two), "--no-progress"]) == cli.EXIT_SOFTWARE
    assert "has no rope series funnel.rope.parquet beside it" in caplog.text
    with pytest.raises(SystemExit) as exc:
        cli.main(["animate", str(x8_run), "--speed", "0"])
    assert exc.value.code == cli.EXIT_USAGE


def test_the_vehicle_is_drawn_in_the_attitude_the_plant_flew() -> None:
    """quaternion_matrices inverts the plant's rotation matrix → quaternion (sim.plant.exudyn_plant._quaternion)."""
    from sim.plant.exudyn_plant import _quaternion

    rng = np.random.default_rng(26)
    for _ in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(-np.pi, np.pi)
        k = np.array(
            [[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]
        )
        r = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k  # Rodrigues
        q = np.array([_quaternion(r.ravel().tolist(), (1.0, 0.0, 0.0, 0.0))])
        np.testing.assert_allclose(quaternion_matrices(q)[0], r, atol=1e-12)
