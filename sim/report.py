"""The experiment's report: per-run metrics, the claims C1–C5, ``summary.json`` / ``summary.md`` and Figs. 3–7.

Everything is recomputed from what the master wrote (``<out>/<condition>/<controller>.csv`` + ``.json``), so
``python -m sim report`` can be rerun on old results. A diverged run is reported with its metrics up to the
divergence; the claims that need it do not hold and say why. Missing runs are listed, never invented.
"""

from __future__ import annotations

import json
import math
import time
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on CI or over ssh

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from sim import metrics
from sim.missions import ALL_RUNS, CONDITIONS, Condition, ControllerName

FloatArray = NDArray[np.float64]

#: Software failures, as opposed to a plant that left physics: a run that stopped for one of these is a bug to
#: fix, and ``python -m sim all`` exits non-zero for it.
SOFTWARE_CAUSES = frozenset({"fmu_error", "fmu_non_finite_output"})

STYLE: Mapping[str, Mapping[str, object]] = {
    "funnel": {"color": "tab:blue", "label": "funnel MRAC (Thm. IV.1)", "lw": 1.3},
    "classical": {"color": "tab:red", "label": "classical robust MRAC", "lw": 1.3},
    "baseline": {
        "color": "0.45",
        "label": "baseline (no adaptation)",
        "lw": 1.0,
        "ls": "--",
    },
}
CONDITION_TITLE = {
    "nominal": "nominal (no payload)",
    "offnominal": "off-nominal (rope + ball)",
}


class ReportError(RuntimeError):
    """The results directory cannot be reported on (nothing there, or a file that cannot be read)."""


@dataclass
class RunData:
    """One run as written by the master: its columns and its JSON sidecar."""

    condition: Condition
    controller: ControllerName
    columns: dict[str, FloatArray]
    meta: dict[str, object]
    csv_path: Path

    @property
    def run_id(self) -> str:
        return f"{self.condition}/{self.controller}"

    @property
    def diverged(self) -> bool:
        return bool(self.meta.get("diverged"))

    @property
    def divergence_text(self) -> str | None:
        d = self.meta.get("divergence")
        if not isinstance(d, Mapping):
            return None
        return f"stopped at t = {float(d['time']):.3f} s: {d['cause']} ({d['detail']})"

    @property
    def failure_is_software(self) -> bool:
        d = self.meta.get("divergence")
        return isinstance(d, Mapping) and d.get("cause") in SOFTWARE_CAUSES

    def col(self, name: str) -> FloatArray:
        return self.columns[name]

    def has(self, name: str) -> bool:
        return name in self.columns

    @property
    def time(self) -> FloatArray:
        return self.columns["time"]

    @property
    def yaw_reference(self) -> str | None:
        """The FMU's ``yaw_reference`` the run set; None for a run that predates the parameter."""
        y = _get(self.meta, "fmu", "parameters", "yaw_reference")
        return str(y) if y is not None else None

    def wall_time(self) -> float | None:
        w = self.meta.get("wall_time")
        return float(w["total"]) if isinstance(w, Mapping) and "total" in w else None


def read_csv(path: Path) -> dict[str, FloatArray]:
    """Columns of a master CSV by header name. Raises :class:`ReportError` naming the file on a bad file."""
    try:
        with path.open() as fh:
            header = fh.readline().strip()
            if not header:
                raise ReportError(f"{path} is empty (no header line); rerun the run")
            names = header.split(",")
            data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except (OSError, ValueError) as exc:
        raise ReportError(f"cannot read {path}: {exc}; rerun the run") from exc
    if data.size and data.shape[1] != len(names):
        raise ReportError(
            f"{path}: {data.shape[1]} values per row but {len(names)} header names; rerun the run"
        )
    if not data.size:
        data = np.zeros((0, len(names)))
    return {n: data[:, i] for i, n in enumerate(names)}


def load_run(
    out_dir: Path, condition: Condition, controller: ControllerName
) -> RunData | None:
    """The run's CSV + sidecar, or None when it was not run."""
    csv_path = out_dir / condition / f"{controller}.csv"
    json_path = csv_path.with_suffix(".json")
    if not csv_path.is_file():
        return None
    if not json_path.is_file():
        raise ReportError(f"{csv_path} has no sidecar {json_path.name}; rerun the run")
    try:
        meta = json.loads(json_path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ReportError(f"cannot read {json_path}: {exc}; rerun the run") from exc
    return RunData(condition, controller, read_csv(csv_path), meta, csv_path)


def load_runs(out_dir: Path) -> dict[str, RunData]:
    runs: dict[str, RunData] = {}
    for condition, controller in ALL_RUNS:
        run = load_run(out_dir, condition, controller)
        if run is not None:
            runs[run.run_id] = run
    return runs


# ----------------------------------------------------------------------------------------------------------------
# Summary
# ----------------------------------------------------------------------------------------------------------------


def run_summary(run: RunData) -> tuple[dict[str, object], metrics.RunSummary]:
    """The run's entry of ``summary.json`` and what the claims need of it."""
    m = metrics.run_metrics(run.columns, wall_time=run.wall_time())
    rtf = run.meta.get("real_time_factor")
    timers = run.meta.get("wall_time")
    entry: dict[str, object] = {
        "diverged": run.diverged,
        "divergence": run.meta.get("divergence"),
        "csv": str(run.csv_path),
        "yaw_reference": run.yaw_reference,
        "simulated_time": run.meta.get("simulated_time"),
        "real_time_factor": rtf,
        "timers": timers,
        **m,
    }
    t, e = _valid_error(run)
    curve = (t, metrics.l2_norm_history(t, e)) if t.size > 1 else None
    return entry, metrics.RunSummary(m, run.diverged, run.divergence_text, curve)


def _valid_error(run: RunData) -> tuple[FloatArray, FloatArray]:
    t, e = run.time, run.col(metrics.ERROR)
    ok = np.isfinite(t) & np.isfinite(e)
    return t[ok], e[ok]


def _flatten(d: object, prefix: str = "") -> dict[str, object]:
    if isinstance(d, Mapping):
        out: dict[str, object] = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}/{k}"))
        return out
    return {prefix: d}


def shared_gains_check(runs: Mapping[str, RunData]) -> dict[str, object]:
    """The experiment's premise, checked on what was flown: every run used the same FMU, and the gains files it
    ships for the controllers differ only in the controller kind and the funnel block."""
    paths = {str(_get(r.meta, "fmu", "path")) for r in runs.values()}
    hashes = {str(_get(r.meta, "fmu", "sha256")) for r in runs.values()}
    params = {
        json.dumps(_get(r.meta, "fmu", "parameters", "gains_file"))
        for r in runs.values()
    }
    out: dict[str, object] = {
        "same_fmu": len(hashes) == 1,
        "fmu_sha256": sorted(hashes),
    }
    if params != {"null"}:
        out.update(
            identical=False, reason="a run set gains_file; compare those files by hand"
        )
        return out
    fmu = Path(next(iter(paths)))
    try:
        with zipfile.ZipFile(fmu) as z:
            gains = {
                Path(n).stem: _flatten(json.loads(z.read(n)))
                for n in z.namelist()
                if n.startswith("resources/gains/") and n.endswith(".json")
            }
    except (OSError, zipfile.BadZipFile, json.JSONDecodeError, KeyError) as exc:
        out.update(identical=None, reason=f"cannot read the gains in {fmu}: {exc}")
        return out
    own = (
        "/controller",
        "/funnel",
    )  # what may legitimately differ between the controllers
    shared = {
        name: {k: v for k, v in g.items() if not k.startswith(own)}
        for name, g in gains.items()
    }
    names = sorted(shared)
    differences = sorted(
        {
            k
            for a in names
            for b in names
            for k in set(shared[a]) | set(shared[b])
            if shared[a].get(k, "<absent>") != shared[b].get(k, "<absent>")
        }
    )
    out.update(
        identical=not differences and len(names) > 1,
        files=[f"resources/gains/{n}.json" for n in names],
        excluded=list(own),
        differences=differences,
    )
    return out


def summarize(runs: Mapping[str, RunData]) -> dict[str, object]:
    entries: dict[str, object] = {}
    claim_inputs: dict[str, metrics.RunSummary] = {}
    for rid, run in runs.items():
        entries[rid], claim_inputs[rid] = run_summary(run)
    claims = metrics.evaluate_claims(claim_inputs)
    missing = [f"{c}/{k}" for c, k in ALL_RUNS if f"{c}/{k}" not in runs]
    return {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "conventions": {
            "error": "‖e‖ = ‖x − x_ref‖ (FMU output error.norm); claims C1–C3 are decided on it",
            "user_error": "‖[p; v] − [p_user; v_user]‖ (error.user_norm), reported beside",
            "l2": "√(cumtrapz(t, ‖e‖²)) over the logged run",
            "l2_transient_cut_s": metrics.L2_TRANSIENT_CUT,
            "thrust_transient_cut_s": metrics.THRUST_TRANSIENT_CUT,
            "thrust_band_N": [metrics.THRUST_MIN, metrics.THRUST_MAX],
            "baseline": "adaptation off; reported beside the paper's runs, not part of any claim",
        },
        "missing_runs": missing,
        "shared_gains": shared_gains_check(runs),
        "runs": entries,
        "claims": claims,
    }


def _finite_or_none(x: object) -> object:
    """JSON has no NaN/Inf: they become null (and the markdown shows "—")."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, Mapping):
        return {str(k): _finite_or_none(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite_or_none(v) for v in x]
    if isinstance(x, np.generic):
        return _finite_or_none(x.item())
    return x


def _fmt(x: object, digits: int = 4) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return "—" if not math.isfinite(x) else f"{x:.{digits}g}"
    return str(x)


def _get(d: object, *keys: str) -> object:
    for k in keys:
        if not isinstance(d, Mapping) or k not in d:
            return None
        d = d[k]
    return d


def _yaw_reference_line(runs: Mapping[str, object]) -> str:
    used = {rid: _get(r, "yaw_reference") or "not recorded" for rid, r in runs.items()}
    kinds = set(used.values())
    which = (
        f"{kinds.pop()} in every run"
        if len(kinds) == 1
        else "; ".join(f"{rid} {y}" for rid, y in used.items())
    )
    return (
        f"Yaw reference (FMU parameter yaw_reference): {which}. smooth = C² from the initial yaw; "
        "tangent_step = the reference simulator's rule, which steps by 0.11 rad at t = 0.015 s."
    )


def summary_markdown(summary: Mapping[str, object]) -> str:
    runs = summary["runs"]
    assert isinstance(runs, Mapping)
    lines = [
        "# Funnel MRAC on the X8: summary",
        "",
        (
            f"Created {summary['created']}. ‖e‖ = ‖x − x_ref‖ (the claims' error); ‖e_user‖ = "
            "‖[p; v] − [p_user; v_user]‖ (beside). L2 = √∫‖e‖²dt. Thrusts in N; *requested* is the mixer output "
            f"before saturation, band [{metrics.THRUST_MIN}, {metrics.THRUST_MAX}] N; 'sat.' = fraction of steps "
            "with any motor's request outside the band."
        ),
        "",
        (
            "| run | status | RMS ‖e‖ | max ‖e‖ | L2 ‖e‖ | RMS ‖e_user‖ | L2 ‖e_user‖ | applied min–max "
            "| requested min–max | sat. whole / after cut | min H | wall s | RTF |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for rid, r in runs.items():
        status = "diverged" if _get(r, "diverged") else "completed"
        if _get(r, "diverged"):
            d = _get(r, "divergence")
            status += f" at {_fmt(_get(d, 'time'))} s ({_get(d, 'cause')})"
        th = _get(r, "thrust")
        lines.append(
            "| "
            + " | ".join(
                [
                    rid,
                    status,
                    _fmt(_get(r, "error", "rms")),
                    _fmt(_get(r, "error", "max")),
                    _fmt(_get(r, "error", "l2")),
                    _fmt(_get(r, "user_error", "rms")),
                    _fmt(_get(r, "user_error", "l2")),
                    f"{_fmt(_get(th, 'applied_min'))}–{_fmt(_get(th, 'applied_max'))}",
                    f"{_fmt(_get(th, 'requested_min'))}–{_fmt(_get(th, 'requested_max'))}",
                    (
                        f"{_fmt(_get(th, 'whole_run', 'saturated_fraction'), 3)} / "
                        f"{_fmt(_get(th, 'after_transient', 'saturated_fraction'), 3)}"
                    ),
                    _fmt(_get(r, "min_H")),
                    _fmt(_get(r, "wall_time"), 3),
                    _fmt(_get(r, "real_time_factor"), 3),
                ]
            )
            + " |"
        )
    lines += ["", _yaw_reference_line(runs)]
    g = summary.get("shared_gains")
    if isinstance(g, Mapping):
        lines += [
            "",
            f"Same FMU for every run: {_fmt(g.get('same_fmu'))}; gains shared by the controllers identical "
            f"(all but {', '.join(g.get('excluded') or [])}): {_fmt(g.get('identical'))}"
            + (
                f" — differences: {', '.join(g['differences'])}"
                if g.get("differences")
                else ""
            )
            + (f" ({g['reason']})" if g.get("reason") else "")
            + ".",
        ]
    missing = summary.get("missing_runs") or []
    if missing:
        lines += ["", f"Not run: {', '.join(missing)}."]  # type: ignore[arg-type]
    case_lines = [
        f"| {rid} | "
        + " | ".join(
            _fmt(_get(r, "eta_case_fraction", str(k)) or 0.0, 3) for k in range(1, 6)
        )
        + " |"
        for rid, r in runs.items()
        if str(rid).endswith("/funnel") and _get(r, "eta_case_fraction")
    ]
    if case_lines:
        lines += [
            "",
            (
                "Share of steps in each case of the η law (16a H ≤ δ2, 16b σ_nom, 16c η at √δ1, "
                "16d η at √(η_max − δ3), 16e ‖e‖ ≤ e_min):"
            ),
            "",
            "| run | 16a | 16b | 16c | 16d | 16e |",
            "|---|---|---|---|---|---|",
            *case_lines,
        ]
    lines += ["", "## Claims", ""]
    claims = summary["claims"]
    assert isinstance(claims, Mapping)
    for cid, c in claims.items():
        lines.append(
            f"- **{cid}: {'HOLDS' if _get(c, 'holds') else 'DOES NOT HOLD'}** — {_claim_text(cid, c)}"
        )
    lines.append("")
    return "\n".join(lines)


def _claim_text(cid: str, c: Mapping[str, object]) -> str:
    if "reason" in c:
        return str(c["reason"])
    if cid in ("C1", "C2"):
        u = c["user_error"]
        return (
            f"{c['statement']}: RMS {_fmt(_get(c, 'rms', 'funnel'))} vs {_fmt(_get(c, 'rms', 'classical'))} m "
            f"({'<' if _get(c, 'rms', 'holds') else 'not <'}), L2 {_fmt(_get(c, 'l2', 'funnel'))} vs "
            f"{_fmt(_get(c, 'l2', 'classical'))} ({'<' if _get(c, 'l2', 'holds') else 'not <'}). Beside: "
            f"user-trajectory error RMS {_fmt(_get(u, 'rms', 'funnel'))} vs {_fmt(_get(u, 'rms', 'classical'))}, "
            f"L2 {_fmt(_get(u, 'l2', 'funnel'))} vs {_fmt(_get(u, 'l2', 'classical'))} "
            f"(funnel smaller on both: {_fmt(_get(u, 'funnel_smaller_on_both'))})."
        )
    if cid == "C3":
        a = _get(c, "l2_after_cut")
        cr = _get(c, "curve_reading")
        return (
            f"{c['statement']} (cut {c['cut']} s): {_fmt(_get(a, 'offnominal/funnel'))} vs "
            f"{_fmt(_get(a, 'nominal/classical'))}. Whole run: "
            f"{_fmt(_get(c, 'l2_whole_run', 'offnominal/funnel'))} vs "
            f"{_fmt(_get(c, 'l2_whole_run', 'nominal/classical'))}. Fig. 6 read literally (L2 from t = 0, "
            f"off-nominal funnel below nominal classical at every t ≥ cut): "
            f"{_fmt(_get(cr, 'below_at_every_t_after_cut'))}, below for "
            f"{_fmt(_get(cr, 'fraction_of_time_below'), 3)} of that time."
        )
    if cid == "C4":
        parts = []
        for rid, r in (c.get("runs") or {}).items():  # type: ignore[union-attr]
            w, a = _get(r, "whole_run"), _get(r, "after_transient")
            parts.append(
                f"{rid} requested {_fmt(_get(w, 'requested_min'))}–{_fmt(_get(w, 'requested_max'))} N, "
                f"outside the band in {_fmt(_get(w, 'violating_steps'))} steps "
                f"({_fmt(_get(w, 'saturated_fraction'), 3)}){_when(w)}; after {c['transient_cut']} s "
                f"{_fmt(_get(a, 'requested_min'))}–{_fmt(_get(a, 'requested_max'))} N, "
                f"{_fmt(_get(a, 'violating_steps'))} steps ({_fmt(_get(a, 'saturated_fraction'), 3)})"
                f"{_when(a)}"
            )
        return (
            f"{c['statement']}, whole run: {_fmt(c['holds'])}; after the {c['transient_cut']} s transient: "
            f"{_fmt(c['holds_after_transient'])}. " + "; ".join(parts) + "."
        )
    if cid == "C5":
        parts = [
            f"{rid}: min margin (η_max − η²) − eᵀMe = {_fmt(_get(r, 'min'))} at t = "
            f"{_fmt(_get(r, 'time_of_min'))} s, {_fmt(_get(r, 'violations'))} violating steps, "
            f"min H = {_fmt(_get(r, 'min_H'))}"
            for rid, r in (c.get("runs") or {}).items()  # type: ignore[union-attr]
        ]
        return f"{c['statement']}: " + "; ".join(parts) + "."
    return json.dumps(_finite_or_none(c))


def _when(stats: object) -> str:
    first, last = (
        _get(stats, "first_violation_time"),
        _get(stats, "last_violation_time"),
    )
    if first is None:
        return ""
    return f" at t = {_fmt(first)}–{_fmt(last)} s"


def write_summary(summary: Mapping[str, object], out_dir: Path) -> tuple[Path, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    js, md = out_dir / "summary.json", out_dir / "summary.md"
    js.write_text(
        json.dumps(_finite_or_none(summary), indent=2, allow_nan=False) + "\n"
    )
    md.write_text(summary_markdown(summary))
    return js, md


# ----------------------------------------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------------------------------------


def _runs_of(runs: Mapping[str, RunData], condition: str) -> list[RunData]:
    return [r for r in runs.values() if r.condition == condition]


def _plot(
    ax: Axes, run: RunData, x: FloatArray, y: FloatArray, **extra: object
) -> None:
    style = dict(STYLE[run.controller])
    label = str(style.pop("label")) + (" (diverged)" if run.diverged else "")
    style.update(extra)
    ax.plot(x, y, label=label, **style)  # type: ignore[arg-type]


def _mark_divergence(ax: Axes, run: RunData) -> None:
    d = run.meta.get("divergence")
    if isinstance(d, Mapping):
        ax.axvline(
            float(d["time"]), color=STYLE[run.controller]["color"], ls=":", lw=1.0
        )  # type: ignore[arg-type]


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _empty(ax: Axes, text: str) -> None:
    ax.text(
        0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4"
    )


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
            style = dict(STYLE[r.controller])
            label = str(style.pop("label")) + (" (diverged)" if r.diverged else "")
            ax.plot(
                r.col("plant.pos.x"),
                r.col("plant.pos.y"),
                -r.col("plant.pos.z"),
                label=label,
                **style,  # type: ignore[arg-type]
            )
        ax.set_xlabel("x north [m]")
        ax.set_ylabel("y east [m]")
        ax.set_zlabel("altitude −z [m]")
        ax.set_title(f"({'ab'[i]}) {CONDITION_TITLE[cond]}")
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


def fig5_thrust(runs: Mapping[str, RunData], condition: str, path: Path) -> Path:
    """Fig. 5: total thrust u1, then each motor's applied (solid) and requested (dotted) thrust with the band."""
    cruns = [
        r for r in _runs_of(runs, condition) if r.controller in ("funnel", "classical")
    ]
    fig = plt.figure(figsize=(12, 13))
    grid = fig.add_gridspec(5, 2, height_ratios=[1.3, 1, 1, 1, 1])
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
    for m in range(metrics.N_MOTORS):
        axm = fig.add_subplot(grid[1 + m // 2, m % 2], sharex=ax)
        axm.axhspan(
            metrics.THRUST_MIN, metrics.THRUST_MAX, color="tab:green", alpha=0.08
        )
        for lim in (metrics.THRUST_MIN, metrics.THRUST_MAX):
            axm.axhline(lim, color="tab:green", lw=0.8, ls="--")
        for r in cruns:
            applied, requested = f"motor.thrust[{m + 1}]", f"motor.requested[{m + 1}]"
            if r.has(applied):
                _plot(axm, r, r.time, r.col(applied), lw=0.9)
            if r.has(requested):
                c = STYLE[r.controller]["color"]
                axm.plot(r.time, r.col(requested), color=c, lw=0.7, ls=":", alpha=0.9)  # type: ignore[arg-type]
        axm.set_ylabel(f"T{m + 1} [N]")
        axm.grid(alpha=0.3)
        lo = min(
            [metrics.THRUST_MIN - 0.5]
            + [
                float(np.nanmin(r.col(f"motor.requested[{m + 1}]")))
                for r in cruns
                if r.time.size
            ]
        )
        hi = max(
            [metrics.THRUST_MAX + 0.5]
            + [
                float(np.nanmax(r.col(f"motor.requested[{m + 1}]")))
                for r in cruns
                if r.time.size
            ]
        )
        axm.set_ylim(max(lo, -15.0), min(hi, 25.0))
        if m >= 6:
            axm.set_xlabel("t [s]")
    fig.suptitle(
        f"Fig. 5 — thrust, {CONDITION_TITLE[condition]}: solid = applied (after saturation), dotted = requested "
        f"(mixer output), band [{metrics.THRUST_MIN}, {metrics.THRUST_MAX}] N"
    )
    return _save(fig, path)


def fig6_l2(runs: Mapping[str, RunData], path: Path) -> Path:
    """Fig. 6: √cumtrapz ‖e‖²; the off-nominal panel also shows nominal classical (C3) and the cut."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for j, cond in enumerate(CONDITIONS):
        ax = axes[j]
        cruns = _runs_of(runs, cond)
        for r in cruns:
            t, e = _valid_error(r)
            if t.size > 1:
                _plot(ax, r, t, metrics.l2_norm_history(t, e))
                _mark_divergence(ax, r)
        nc = runs.get("nominal/classical")
        if cond == "offnominal" and nc is not None:
            t, e = _valid_error(nc)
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
    return [
        fig3_paths(runs, fig_dir / "fig3_path.png"),
        fig4_errors(runs, fig_dir / "fig4_error.png"),
        fig5_thrust(runs, "nominal", fig_dir / "fig5_thrust_nominal.png"),
        fig5_thrust(runs, "offnominal", fig_dir / "fig5_thrust_offnominal.png"),
        fig6_l2(runs, fig_dir / "fig6_l2.png"),
        fig7_funnel(runs, fig_dir / "fig7_funnel.png"),
    ]


@dataclass(frozen=True)
class Report:
    summary: dict[str, object]
    summary_json: Path
    summary_md: Path
    figures: list[Path]


def build_report(out_dir: Path | str = "results", *, figures: bool = True) -> Report:
    """Read every run under ``out_dir``, write ``summary.json``, ``summary.md`` and ``figures/*.png``."""
    out = Path(out_dir)
    runs = load_runs(out)
    if not runs:
        raise ReportError(
            f"no runs under {out}/ (expected {out}/<condition>/<controller>.csv); run `python -m sim all` first"
        )
    summary = summarize(runs)
    figs = make_figures(runs, out / "figures") if figures else []
    summary["figures"] = [str(p) for p in figs]
    js, md = write_summary(summary, out)
    return Report(summary, js, md, figs)
