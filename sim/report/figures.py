"""Figs. 3–7 of the paper from the runs the master wrote (one PNG each; Fig. 5 once per condition)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on CI or over ssh

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from sim.report import metrics
from sim.report.results import FloatArray, RunData, runs_airframe, thrust_band
from sim.run.config import CONDITIONS


@dataclass(frozen=True)
class LineStyle:
    color: str
    label: str
    lw: float
    ls: str = "-"


STYLE: Mapping[str, LineStyle] = {
    "funnel": LineStyle("tab:blue", "funnel MRAC (Thm. IV.1)", 1.3),
    "classical": LineStyle("tab:red", "classical robust MRAC", 1.3),
    "baseline": LineStyle("0.45", "baseline (no adaptation)", 1.0, "--"),
}
CONDITION_TITLE = {
    "nominal": "nominal (no payload)",
    "offnominal": "off-nominal (rope + ball)",
}


def _label(run: RunData) -> str:
    return STYLE[run.controller].label + (" (diverged)" if run.diverged else "")


def _runs_of(runs: Mapping[str, RunData], condition: str) -> list[RunData]:
    return [r for r in runs.values() if r.condition == condition]


def _plot(
    ax: Axes, run: RunData, x: FloatArray, y: FloatArray, lw: float | None = None
) -> None:
    s = STYLE[run.controller]
    ax.plot(x, y, label=_label(run), color=s.color, lw=lw or s.lw, ls=s.ls)


def _mark_divergence(ax: Axes, run: RunData) -> None:
    d = run.divergence
    if d is not None:
        ax.axvline(d.time, color=STYLE[run.controller].color, ls=":", lw=1.0)


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _empty(ax: Axes, text: str) -> None:
    # a 3-D axes' text() wants (x, y, z): its 2-D text in axes coordinates is text2D
    put = getattr(ax, "text2D", ax.text)
    put(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")


def fig3_paths(runs: Mapping[str, RunData], path: Path) -> Path:
    """Fig. 3: the user trajectory and the flown tracking-marker paths, altitude up (−z NED)."""
    fig = plt.figure(figsize=(12, 5.5))
    for i, cond in enumerate(CONDITIONS):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        cruns = _runs_of(runs, cond)
        if not cruns:
            _empty(ax, "not run")
        ref = next((r for r in cruns if r.has("user.pos.x")), None)
        if ref is not None:
            ax.plot(
                ref.col("user.pos.x"),
                ref.col("user.pos.y"),
                -ref.col("user.pos.z"),
                color="k",
                lw=2.2,
                alpha=0.35,
                label="user trajectory",
            )
        for r in cruns:
            s = STYLE[r.controller]
            ax.plot(
                r.col("plant.pos.x"),
                r.col("plant.pos.y"),
                -r.col("plant.pos.z"),
                label=_label(r),
                color=s.color,
                lw=s.lw,
                ls=s.ls,
            )
        ax.set_xlabel("x north [m]")
        ax.set_ylabel("y east [m]")
        ax.set_zlabel("altitude −z [m]")
        ax.set_title(f"({'ab'[i]}) {CONDITION_TITLE[cond]}")
        if cruns:
            ax.legend(loc="upper left", fontsize=7)
    fig.suptitle("Fig. 3 — lemniscate mission: user trajectory vs flown path")
    return _save(fig, path)


def _time_figure(
    runs: Mapping[str, RunData],
    path: Path,
    title: str,
    panels: Sequence[tuple[str, str, str]],
    controllers: Sequence[str] = ("funnel", "classical", "baseline"),
    logy: bool = False,
) -> Path:
    """Rows = panels (column, y label, panel title), columns = conditions; one line per controller."""
    fig, axes = plt.subplots(
        len(panels), 2, figsize=(12, 3.3 * len(panels)), squeeze=False, sharex=True
    )
    for j, cond in enumerate(CONDITIONS):
        cruns = [r for r in _runs_of(runs, cond) if r.controller in controllers]
        for i, (column, ylabel, ptitle) in enumerate(panels):
            ax = axes[i][j]
            drawn = False
            for r in cruns:
                if r.has(column):
                    _plot(ax, r, r.time, r.col(column))
                    _mark_divergence(ax, r)
                    drawn = True
            if not drawn:
                _empty(ax, "not run")
            ax.set_ylabel(ylabel)
            ax.set_title(
                f"({'abcd'[j]}{i + 1}) {CONDITION_TITLE[cond]}: {ptitle}", fontsize=9
            )
            if logy and drawn:
                ax.set_yscale("log")
            ax.grid(alpha=0.3)
            if drawn:
                ax.legend(fontsize=7)
        axes[-1][j].set_xlabel("t [s]")
    fig.suptitle(title)
    return _save(fig, path)


def fig4_errors(runs: Mapping[str, RunData], path: Path) -> Path:
    return _time_figure(
        runs,
        path,
        "Fig. 4 — tracking error norms",
        [
            (metrics.ERROR, "‖x − x_ref‖", "‖e‖ (reference model)"),
            (
                metrics.USER_ERROR,
                "‖[p;v] − [p_user;v_user]‖",
                "error to the user trajectory",
            ),
        ],
    )


def fig5_thrust(
    runs: Mapping[str, RunData],
    condition: str,
    path: Path,
    band: metrics.Band,
) -> Path:
    """Fig. 5: total thrust u1, then each motor's applied (solid) and requested (dotted) thrust with the band."""
    cruns = [
        r for r in _runs_of(runs, condition) if r.controller in ("funnel", "classical")
    ]
    n_motors = max(
        [metrics.motor_count(r.columns) for r in _runs_of(runs, condition)] or [8]
    )
    rows = (n_motors + 1) // 2
    fig = plt.figure(figsize=(12, 2.6 * (rows + 1)))
    grid = fig.add_gridspec(rows + 1, 2, height_ratios=[1.3] + [1] * rows)
    band_lo, band_hi = band
    ax = fig.add_subplot(grid[0, :])
    for r in _runs_of(runs, condition):
        if r.has("u.thrust"):
            _plot(ax, r, r.time, r.col("u.thrust"))
            _mark_divergence(ax, r)
    ax.set_ylabel("u1 total thrust [N]")
    ax.set_title(f"{CONDITION_TITLE[condition]}: total thrust command", fontsize=9)
    ax.grid(alpha=0.3)
    if _runs_of(runs, condition):
        ax.legend(fontsize=7)
    else:
        _empty(ax, "not run")
    for m in range(n_motors):
        axm = fig.add_subplot(grid[1 + m // 2, m % 2], sharex=ax)
        axm.axhspan(band_lo, band_hi, color="tab:green", alpha=0.08)
        for lim in (band_lo, band_hi):
            axm.axhline(lim, color="tab:green", lw=0.8, ls="--")
        for r in cruns:
            applied, requested = f"motor.thrust[{m + 1}]", f"motor.requested[{m + 1}]"
            if r.has(applied):
                _plot(axm, r, r.time, r.col(applied), lw=0.9)
            if r.has(requested):
                c = STYLE[r.controller].color
                axm.plot(r.time, r.col(requested), color=c, lw=0.7, ls=":", alpha=0.9)
        axm.set_ylabel(f"T{m + 1} [N]")
        axm.grid(alpha=0.3)
        lo = min(
            [band_lo - 0.5]
            + [
                float(np.nanmin(r.col(f"motor.requested[{m + 1}]")))
                for r in cruns
                if r.time.size
            ]
        )
        hi = max(
            [band_hi + 0.5]
            + [
                float(np.nanmax(r.col(f"motor.requested[{m + 1}]")))
                for r in cruns
                if r.time.size
            ]
        )
        axm.set_ylim(max(lo, -15.0), min(hi, 25.0))
        if m >= n_motors - 2:
            axm.set_xlabel("t [s]")
    fig.suptitle(
        f"Fig. 5 — thrust, {CONDITION_TITLE[condition]}: solid = applied (after saturation), dotted = requested "
        f"(mixer output), band [{band_lo}, {band_hi}] N"
    )
    return _save(fig, path)


def fig6_l2(runs: Mapping[str, RunData], path: Path) -> Path:
    """Fig. 6: √cumtrapz ‖e‖²; the off-nominal panel also shows nominal classical (C3) and the cut."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for j, cond in enumerate(CONDITIONS):
        ax = axes[j]
        cruns = _runs_of(runs, cond)
        for r in cruns:
            t, e = r.valid_error()
            if t.size > 1:
                _plot(ax, r, t, metrics.l2_norm_history(t, e))
                _mark_divergence(ax, r)
        nc = runs.get("nominal/classical")
        if cond == "offnominal" and nc is not None:
            t, e = nc.valid_error()
            if t.size > 1:
                ax.plot(
                    t,
                    metrics.l2_norm_history(t, e),
                    color="tab:red",
                    lw=1.0,
                    ls="-.",
                    alpha=0.6,
                    label="classical, nominal (C3)",
                )
            ax.axvline(
                metrics.L2_TRANSIENT_CUT,
                color="0.5",
                lw=0.8,
                ls=":",
                label="C3 transient cut",
            )
        if not cruns:
            _empty(ax, "not run")
        else:
            ax.legend(fontsize=7)
        ax.set_title(f"({'ab'[j]}) {CONDITION_TITLE[cond]}", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("L2 norm √∫‖e‖²dt")
    fig.suptitle("Fig. 6 — L2 norm of the tracking error ‖x − x_ref‖")
    return _save(fig, path)


def fig7_funnel(runs: Mapping[str, RunData], path: Path) -> Path:
    """Fig. 7: funnel diameter η_max − η² and the weighted error eᵀMe (funnel runs), log scale."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), sharey=True)
    for j, cond in enumerate(CONDITIONS):
        ax = axes[j]
        r = runs.get(f"{cond}/funnel")
        if r is None or not r.has("funnel.diameter"):
            _empty(ax, "not run")
        else:
            ax.plot(
                r.time,
                r.col("funnel.diameter"),
                color="tab:blue",
                lw=1.4,
                label="diameter η_max − η²",
            )
            ax.plot(
                r.time,
                r.col("funnel.weighted_error"),
                color="tab:orange",
                lw=1.0,
                label="eᵀMe",
            )
            _mark_divergence(ax, r)
            ax.set_yscale("log")
            ax.legend(fontsize=7)
        ax.set_title(f"({'ab'[j]}) {CONDITION_TITLE[cond]}", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("[—]")
    fig.suptitle("Fig. 7 — funnel diameter and weighted tracking error (funnel MRAC)")
    return _save(fig, path)


def make_figures(runs: Mapping[str, RunData], fig_dir: Path) -> list[Path]:
    band = thrust_band(runs_airframe(dict(runs)))
    return [
        fig3_paths(runs, fig_dir / "fig3_path.png"),
        fig4_errors(runs, fig_dir / "fig4_error.png"),
        fig5_thrust(runs, "nominal", fig_dir / "fig5_thrust_nominal.png", band),
        fig5_thrust(runs, "offnominal", fig_dir / "fig5_thrust_offnominal.png", band),
        fig6_l2(runs, fig_dir / "fig6_l2.png"),
        fig7_funnel(runs, fig_dir / "fig7_funnel.png"),
    ]
