"""``python -m sim.analysis.dip``: which term drives a run's lowest motor request in a time window (issue 12, item 2).

The run's logged measurements are replayed through the controller core (``cargo run --example
replay_diagnostics``), which gives the internal terms the FMU does not output; the replay is checked against the
run's own logged requests. The figure shows, per run: the lowest motor's request split into the mixer's four
contributions (u1/8 and the roll, pitch and yaw moments), the outer loop's vertical command μ_z split into the
reference-model feed-forward m̂·v̇_ref,z, the PD feedback and the adaptive μ_ad,z (with the safety scale), and the
roll/pitch references against the measured attitude.

Example (the figure committed as docs/figures/offnominal_funnel_dip.png)::

    python -m sim.analysis.dip --run /tmp/yaw-ts/offnominal/funnel.csv:tangent_step \\
        --run results/offnominal/funnel.csv:smooth --out docs/figures/offnominal_funnel_dip.png
"""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from sim.plant.airframe import load_airframe
from sim.report.results import thrust_band

Table = dict[str, NDArray[np.float64]]
ROOT = Path(__file__).resolve().parents[2]
# The X8's mixer rows (roll, pitch, yaw signs; reference §2.3); this diagnostic is the X8's (issue 12).
SIGNS = np.array(
    [
        [1, -1, -1],
        [1, 1, 1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, -1],
        [-1, 1, 1],
        [-1, -1, -1],
    ],
    dtype=float,
)


def _table(text: str) -> Table:
    data = np.genfromtxt(io.StringIO(text), delimiter=",", names=True, deletechars="")
    return {str(n): np.asarray(data[n], dtype=float) for n in data.dtype.names or ()}


def replay(csv: Path, controller: str, yaw: str, t0: float, t1: float) -> Table:
    """The core's terms for every tick of ``csv`` with t0 ≤ t ≤ t1."""
    cmd = ["cargo", "run", "-q", "--release", "--example", "replay_diagnostics", "--"]
    out = subprocess.run(
        [*cmd, str(csv), controller, yaw, str(t0), str(t1)],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    return _table(out.stdout)


def analyse(
    csv: Path, yaw: str, t0: float, t1: float
) -> tuple[Table, dict[str, float]]:
    controller = csv.stem
    r = replay(csv, controller, yaw, t0, t1)
    logged = _table(csv.read_text())
    keep = (logged["time"] >= t0) & (logged["time"] <= t1)
    gains = json.loads(
        (
            ROOT
            / "config"
            / "gains"
            / f"{'funnel' if controller == 'funnel' else 'classical'}.json"
        ).read_text()
    )
    mass, kp, kd = (
        gains["vehicle"]["mass"],
        gains["outer"]["k_p"][2],
        gains["outer"]["k_d"][2],
    )
    # the X8's mixer arms l_y, l_x and c_t: its airframe file (the gains files no longer carry a mixer)
    x8 = load_airframe("x8")
    floor = thrust_band(x8)[0]
    lx, ly = (abs(c) for c in x8.motors[0].mixer_position)
    arms = np.array([ly, lx, x8.yaw_torque_coefficient])
    # e_z = x_z − x_ref,z; μ_PD,z = m̂(v̇_ref,z − K_P e_p,z − K_D e_v,z), so the feed-forward is what remains.
    r["feedback.z"] = -mass * (
        kp * (logged["plant.pos.z"][keep] - logged["ref.pos.z"][keep])
        + kd * (logged["plant.vel.z"][keep] - logged["ref.vel.z"][keep])
    )
    r["feedforward.z"] = r["mu_pd.z"] - r["feedback.z"]
    req = np.stack([r[f"requested[{i}]"] for i in range(1, 9)], axis=1)
    lowest = int(np.unravel_index(np.argmin(req), req.shape)[1])
    r["motor"] = req[:, lowest]
    r["from.u1"] = r["u1"] / 8
    for j, axis in enumerate(("u2", "u3", "u4")):
        r[f"from.{axis}"] = SIGNS[lowest, j] * r[axis] / arms[j] / 8
    logged_req = np.stack([r[f"logged[{i}]"] for i in range(1, 9)], axis=1)
    k = int(np.argmin(r["motor"]))
    facts = {
        "motor": lowest + 1,
        "replay_vs_logged_N": float(np.max(np.abs(req - logged_req))),
        "t_min": float(r["time"][k]),
        "min_request": float(r["motor"][k]),
        **{
            f"{n}_at_min": float(r[n][k])
            for n in (
                "from.u1",
                "from.u2",
                "from.u3",
                "from.u4",
                "u1",
                "mu.z",
                "feedforward.z",
                "feedback.z",
                "mu_ad.z",
                "safety_scale",
            )
        },
        "safety_scale_min": float(np.min(r["safety_scale"])),
        "thrust_floor": floor,
        "ticks_below_floor": int(np.sum(r["motor"] < floor)),
    }
    return r, facts


def figure(results: Sequence[tuple[str, Table, dict[str, float]]], out: Path) -> None:
    fig, axes = plt.subplots(
        3, len(results), figsize=(6.5 * len(results), 10), sharex=True, squeeze=False
    )
    for col, (label, r, f) in enumerate(results):
        t = r["time"]
        a = axes[0, col]
        a.plot(t, r["motor"], "k", lw=2, label=f"motor {f['motor']} requested")
        for n, name in (
            ("from.u1", "u1/8"),
            ("from.u2", "roll u2"),
            ("from.u3", "pitch u3"),
            ("from.u4", "yaw u4"),
        ):
            a.plot(t, r[n], label=name)
        floor = f["thrust_floor"]
        a.axhline(floor, color="r", ls="--", lw=1, label=f"floor {floor} N")
        a.set_ylabel("N")
        a.set_title(
            f"{label}: lowest request {f['min_request']:.3f} N at t = {f['t_min']:.3f} s"
        )
        a.legend(fontsize=7, ncol=2)
        a.grid(alpha=0.3)
        a = axes[1, col]
        a.plot(t, r["mu.z"], "k", lw=2, label="μ_z (after safety; u1 ≈ W − μ_z)")
        a.plot(t, r["feedforward.z"], label="m̂·v̇_ref,z (reference-model feed-forward)")
        a.plot(t, r["feedback.z"], label="PD feedback −m̂(K_P e_p + K_D e_v)_z")
        a.plot(t, r["mu_ad.z"], label="adaptive μ_ad,z")
        a.plot(t, r["weight"], "grey", ls=":", label="W = m̂g")
        a.set_ylabel("N (NED z, + = down)")
        a.set_title(f"outer loop, vertical; safety scale ≥ {f['safety_scale_min']:.3f}")
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
        a = axes[2, col]
        for n, name in (("roll", "roll"), ("pitch", "pitch")):
            line = a.plot(t, np.degrees(r[f"{n}_ref"]), label=f"{name} ref")[0]
            a.plot(
                t,
                np.degrees(r[n]),
                color=line.get_color(),
                ls="--",
                label=f"{name} measured",
            )
        a.set_ylabel("deg")
        a.set_xlabel("t (s)")
        a.set_title("attitude extraction: references vs measured")
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m sim.analysis.dip", description=__doc__.splitlines()[0]
    )
    p.add_argument(
        "--run", action="append", required=True, help="CSV:YAW_REFERENCE (repeatable)"
    )
    p.add_argument(
        "--from",
        dest="t0",
        type=float,
        default=1.1,
        help="window start, s (default 1.1)",
    )
    p.add_argument(
        "--to", dest="t1", type=float, default=1.5, help="window end, s (default 1.5)"
    )
    p.add_argument(
        "--out", type=Path, default=Path("docs/figures/offnominal_funnel_dip.png")
    )
    args = p.parse_args(argv)
    results = []
    for spec in args.run:
        path, _, yaw = spec.rpartition(":")
        if not path or yaw not in ("smooth", "tangent_step"):
            p.error(f"--run expects CSV:smooth or CSV:tangent_step, got {spec!r}")
        r, facts = analyse(Path(path), yaw, args.t0, args.t1)
        print(
            f"{path} ({yaw}): " + ", ".join(f"{k} = {v:.4g}" for k, v in facts.items())
        )
        results.append((f"{Path(path).parent.name}/{Path(path).stem}, {yaw}", r, facts))
    figure(results, args.out)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
