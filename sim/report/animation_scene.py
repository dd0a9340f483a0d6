"""How :mod:`sim.report.animation` draws a frame (matplotlib): the 3-D scene and the two panels beside it.

The picture is east-north-up (right-handed, as a person sees the flight), not Fig. 3's north-east axes. The airframe
file gives each motor's (x, y) only: rotors that share a position (the X8's coaxial pairs) are drawn stacked along
the body z axis, the first in file order on top. Rotor discs are coloured by the applied thrust within
[thrust_min, thrust_max] on a colour map without red, and red while the motor's *requested* thrust is outside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import matplotlib

matplotlib.use("Agg")  # files only

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backend_bases import RendererBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import IdentityTransform
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3D, Poly3DCollection
from numpy.typing import NDArray

from sim.plant.airframe import Airframe
from sim.report.animation import AnimationOptions, Flight

FRAME_INCHES = (12.8, 7.2)
FRAME_DPI = 100
"""1280 × 720 px: even sides, as H.264's yuv420p needs."""
FOLLOW_HALF_WIDTH = 0.5
"""m: the follow camera's box around the vehicle (rope and ball included: they hang ≈ 0.2 m below it)."""
OUT_OF_BAND = "#d62728"
THRUST_CMAP = "viridis"
"""Blue (thrust_min) to yellow (thrust_max): no red in it, so a rotor out of band stands out."""


def enu(ned: NDArray[np.float64]) -> NDArray[np.float64]:
    """NED (…, 3) → the picture's east, north, up."""
    return np.stack([ned[..., 1], ned[..., 0], -ned[..., 2]], axis=-1)


@dataclass(frozen=True)
class RotorGeometry:
    """The vehicle as drawn, in body FRD about the COM."""

    hubs: NDArray[np.float64]
    """(n, 3) rotor centres: the file's (x, y), coaxial rotors stacked along z."""
    radius: float
    """m: 0.4 × the smallest distance between two rotor positions that are not coaxial."""
    circle: NDArray[np.float64]
    """(k, 3) a unit circle in the body x-y plane."""


def rotor_geometry(af: Airframe, segments: int = 24) -> RotorGeometry:
    xy = np.array([m.position for m in af.motors])
    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    apart = d[d > 1e-3]
    radius = 0.4 * float(apart.min()) if apart.size else 0.05
    z = np.zeros(len(xy))
    for i in range(len(xy)):
        same = [j for j in range(len(xy)) if d[i, j] <= 1e-3]
        if len(same) > 1:  # the first in file order on top (−z is up in FRD)
            z[i] = 0.3 * radius * (same.index(i) - 0.5 * (len(same) - 1))
    a = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    circle = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    return RotorGeometry(np.column_stack([xy, z]), radius, circle)


class _Still(Artist):
    """A picture of the whole figure, drawn pixel for pixel under everything else (no resampling, unlike
    figimage, which cost as much as the 3-D scene)."""

    def __init__(self, rgba: NDArray[np.uint8]) -> None:
        super().__init__()
        self.rgba = rgba
        self.set_zorder(-10)

    def draw(self, renderer: RendererBase) -> None:
        gc = renderer.new_gc()
        renderer.draw_image(gc, 0, 0, self.rgba[::-1])
        gc.restore()


class Scene:
    """The figure and every artist of one animation; :meth:`draw` moves them to a time."""

    def __init__(self, flight: Flight, options: AnimationOptions) -> None:
        self.f, self.opt = flight, options
        self.geometry = rotor_geometry(flight.airframe)
        self.fig = plt.figure(figsize=FRAME_INCHES, dpi=FRAME_DPI)
        grid = self.fig.add_gridspec(
            2, 2, width_ratios=[1.35, 1.0], left=0.02, right=0.97, top=0.93, bottom=0.08,
            wspace=0.12, hspace=0.32,
        )  # fmt: skip
        ax3d = self.fig.add_subplot(grid[:, 0], projection="3d")
        assert isinstance(ax3d, Axes3D)
        self.ax3d = ax3d
        self.ax_funnel = self.fig.add_subplot(grid[0, 1])
        self.ax_thrust = self.fig.add_subplot(grid[1, 1], sharex=self.ax_funnel)
        r = flight.run
        self.title = self.fig.suptitle(
            f"{r.run_id} on the {flight.airframe.name}"
            + (f" (diverged at {r.divergence.time:.3f} s)" if r.divergence else "")
            + (f", {options.speed:g}× real time" if options.speed != 1.0 else ""),
            fontsize=12,
        )
        self.norm = Normalize(*flight.band)
        self.cmap = plt.get_cmap(THRUST_CMAP)
        self._scene_3d()
        self._funnel_panel()
        self._thrust_panel()
        self._freeze_still_parts()

    # -- 3-D -----------------------------------------------------------------------------------------------------
    def _scene_3d(self) -> None:
        f, ax = self.f, self.ax3d
        if f.user is not None:
            u = enu(f.user)
            # axlim_clip: matplotlib's 3-D axes do not clip to their box otherwise (the follow camera's box is small)
            ax.plot(u[:, 0], u[:, 1], u[:, 2], color="k", lw=1.2, ls="--", alpha=0.45,
                    label="user (reference) path", axlim_clip=True)  # fmt: skip
        (self.trail,) = ax.plot([], [], [], color="tab:blue", lw=1.3, label="flown path (marker)",
                                axlim_clip=True)  # fmt: skip
        n = f.airframe.n_motors
        (self.arms,) = ax.plot([], [], [], color="0.2", lw=2.0)
        self.rotors = Poly3DCollection(
            [np.zeros((3, 3))] * n, edgecolor="0.15", linewidths=0.6, alpha=0.95
        )
        ax.add_collection3d(self.rotors)
        self.rope_line: Line3D | None = None
        self.ball_dot = None
        if f.ball is not None:
            (self.rope_line,) = ax.plot(
                [], [], [], color="tab:orange", lw=2.4, label="rope"
            )
            (self.ball_dot,) = ax.plot([], [], [], "o", color="0.35", ms=9, mec="k",
                                       label="ball")  # fmt: skip
        self.clock = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, fontsize=13,
                               family="monospace")  # fmt: skip
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_zlabel("up [m]")
        ax.view_init(elev=15, azim=-60)
        for axis in (
            ax.xaxis,
            ax.yaxis,
            ax.zaxis,
        ):  # fewer tick labels: text is most of a 3-D frame's cost
            axis.set_major_locator(MaxNLocator(4))
        # a figure legend over the 3-D axes' corner, so that it is part of the still picture (drawn once)
        handles, labels = ax.get_legend_handles_labels()
        bbox = ax.get_position()
        self.fig.legend(handles, labels, loc="upper left", fontsize=8,
                        bbox_to_anchor=(bbox.x0, bbox.y1 - 0.06))  # fmt: skip
        ax.patch.set_visible(False)  # the still picture (and that legend) shows through
        if self.opt.camera == "fixed":
            pts = [enu(f.com)] + ([enu(f.user)] if f.user is not None else [])
            if f.ball is not None:
                pts.append(enu(f.ball))
            allp = np.concatenate(pts)
            lo, hi = np.nanmin(allp, 0) - 0.3, np.nanmax(allp, 0) + 0.3
            self._limits(lo, hi)
        sm = ScalarMappable(norm=self.norm, cmap=self.cmap)
        cb = self.colorbar = self.fig.colorbar(
            sm, ax=ax, shrink=0.45, pad=0.0, location="bottom", fraction=0.04, aspect=40
        )
        cb.set_label(
            "rotor: applied thrust in the band [N]; red = requested thrust outside it",
            fontsize=8,
        )

    def _limits(self, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> None:
        ax = self.ax3d
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(float(x) for x in (hi - lo)))

    def _draw_3d(self, k: int) -> None:
        f, g = self.f, self.geometry
        c, rot = f.com[k], f.rotation[k]
        trail = enu(f.marker[: k + 1])
        self.trail.set_data_3d(trail[:, 0], trail[:, 1], trail[:, 2])
        hubs = c + g.hubs @ rot.T
        arms = np.full((3 * len(hubs), 3), np.nan)
        arms[0::3], arms[1::3] = c, hubs
        a = enu(arms)
        self.arms.set_data_3d(a[:, 0], a[:, 1], a[:, 2])
        disc = g.radius * g.circle @ rot.T
        self.rotors.set_verts([enu(h + disc) for h in hubs])
        lo, hi = f.band
        colors = [
            OUT_OF_BAND if not lo <= req <= hi else self.cmap(self.norm(app))
            for app, req in zip(f.applied[k], f.requested[k], strict=True)
        ]
        self.rotors.set_facecolor(colors)
        if f.rope is not None and self.rope_line is not None:
            nodes = enu(f.rope.nodes[k])
            if f.ball is not None:
                nodes = np.vstack([nodes, enu(f.ball[k])[None, :]])
            self.rope_line.set_data_3d(nodes[:, 0], nodes[:, 1], nodes[:, 2])
        if f.ball is not None and self.ball_dot is not None:
            b = enu(f.ball[k])
            self.ball_dot.set_data_3d([b[0]], [b[1]], [b[2]])
        if self.opt.camera == "follow":
            centre = enu(c)
            w = FOLLOW_HALF_WIDTH
            self._limits(centre - w, centre + w)

    # -- the panels ----------------------------------------------------------------------------------------------
    def _funnel_panel(self) -> None:
        f, ax = self.f, self.ax_funnel
        r = f.run
        self.diameter: NDArray[np.float64] | None = None
        self.weighted: NDArray[np.float64] | None = None
        ax.set_title("funnel: eᵀMe against the diameter η_max − η²", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        if r.controller != "funnel" or not (
            r.has("funnel.diameter") and r.has("funnel.weighted_error")
        ):
            ax.text(0.5, 0.5, f"no funnel: the {r.controller} controller has none",
                    ha="center", va="center", transform=ax.transAxes, color="0.4")  # fmt: skip
            ax.set_yticks([])
        else:
            ok = np.isfinite(r.time) & np.isfinite(r.col("plant.pos.x"))
            self.diameter = r.col("funnel.diameter")[ok]
            self.weighted = r.col("funnel.weighted_error")[ok]
            ax.plot(
                f.time,
                self.diameter,
                color="tab:blue",
                lw=1.4,
                label="diameter η_max − η²",
            )
            ax.plot(f.time, self.weighted, color="tab:orange", lw=1.0, label="eᵀMe")
            ax.set_yscale("log")
            ax.legend(fontsize=8, loc="lower right")

    def _thrust_panel(self) -> None:
        f, ax = self.f, self.ax_thrust
        lo, hi = f.band
        ax.axhspan(lo, hi, color="tab:green", alpha=0.08)
        for lim in (lo, hi):
            ax.axhline(lim, color="tab:green", lw=0.8, ls="--")
        for i in range(f.airframe.n_motors):
            ax.plot(f.time, f.applied[:, i], lw=0.8, label=f"T{i + 1}")
        out = np.where((f.requested < lo) | (f.requested > hi), f.requested, np.nan)
        if np.isfinite(out).any():
            ax.plot(f.time, out, ".", color=OUT_OF_BAND, ms=2.5)
            ax.plot([], [], ".", color=OUT_OF_BAND, label="requested, out of band")
        span = np.nanmax(f.requested) if f.requested.size else hi
        ax.set_ylim(
            max(min(lo - 0.5, float(np.nanmin(f.requested))), -15.0),
            min(max(hi + 0.5, float(span)), 25.0),
        )
        ax.set_xlim(0.0, max(f.t_end, 1e-3))
        ax.set_xlabel("t [s]")
        ax.set_ylabel("thrust [N]")
        ax.set_title(
            f"motor thrusts (applied) in the band [{lo:g}, {hi:g}] N", fontsize=10
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=5, loc="upper right")

    def _freeze_still_parts(self) -> None:
        """Render what does not move (the two panels, the title, the colour bar) once, as one picture under every
        frame; a frame then draws only the 3-D axes and the cursors, in display pixels over the panels' axes.
        Redrawing the panels' full-length lines cost ≈ 0.19 s of CPU a frame, the 3-D scene ≈ 0.12 s."""
        fig = self.fig
        self.ax3d.set_visible(False)
        canvas = cast(FigureCanvasAgg, fig.canvas)  # matplotlib.use("Agg") above
        canvas.draw()
        still = np.asarray(canvas.buffer_rgba()).copy()
        hidden: list[Artist] = [
            self.ax_funnel,
            self.ax_thrust,
            self.colorbar.ax,
            self.title,
        ]
        for artist in hidden:
            artist.set_visible(False)
        self.ax3d.set_visible(True)
        fig.add_artist(_Still(still))
        pixels = IdentityTransform()
        self.cursors: list[tuple[Axes, Line2D]] = []
        for ax in (self.ax_funnel, self.ax_thrust):
            line = Line2D([], [], color="k", lw=0.9, transform=pixels)
            fig.add_artist(line)
            self.cursors.append((ax, line))
        self.funnel_dots: Line2D | None = None
        if self.diameter is not None:
            self.funnel_dots = Line2D(
                [], [], ls="", marker="o", color="k", ms=4, transform=pixels
            )
            fig.add_artist(self.funnel_dots)

    def draw(self, t: float) -> None:
        k = self.f.row(t)
        tk = float(self.f.time[k])
        self._draw_3d(k)
        self.clock.set_text(f"t = {tk:6.2f} s")
        for ax, line in self.cursors:
            x = float(ax.transData.transform((tk, 1.0))[0])
            line.set_data([x, x], [ax.bbox.y0, ax.bbox.y1])
        if (
            self.funnel_dots is not None
            and self.diameter is not None
            and self.weighted is not None
        ):
            dots = self.ax_funnel.transData.transform(
                [(tk, self.diameter[k]), (tk, self.weighted[k])]
            )
            self.funnel_dots.set_data(dots[:, 0], dots[:, 1])

    def close(self) -> None:
        plt.close(self.fig)
