"""``python -m sim.analysis.delay_margin``: the attitude loop linearized at hover, its phase and delay margin at the
paper's gains, and the limit cycle a delay drives it into (issue 22, docs/latency.md).

**The model, per body axis** (roll, pitch, yaw; the controller core's ``Controller::inner_loop`` at one tick h, its
forward-Euler updates as written there, attitude reference 0):

* angle loop: ω_c = −k_p,angle φ − k_i,angle ∫φ, its derivative −k_p,angle ω − k_i,angle φ;
* rate reference model: ω̇_ref = −k_p,rate_ref ω_ref + k_p,rate_ref ω_c − k_i,rate_ref ∫(ω_ref − ω_c) + ω̇_c;
* rate loop: M = −Ĵ (k_p,rate (ω − ω_ref) + k_i,rate ∫(ω − ω_ref) − ω̇_ref), Ĵ the gains file's diagonal;
* plant: J ω̇ = g M held over the tick (zero-order hold), φ̇ = ω; J the airframe's diagonal, g the moment the motors
  deliver per moment the mixer allocated (physical arms and reaction coefficient against the mixer's; the X8's
  yaw: 0.0353 / 0.01 = 3.53).

Linearized at hover the adaptive terms vanish (K̂ᵀπ is bilinear in K̂ = 0 and the state, and so are the adaptive
rates), so the model is the same for funnel, classical and baseline: the baseline *is* this loop. Left out: the
outer position loop (≈ 1 Hz, it sets the attitude reference), the products of inertia (≤ 4 % of the diagonal),
saturation, and the rope and ball (a pendulum at ≈ 1.5 Hz, decoupled at the rate loop's frequencies).

The loop is broken at the actuator, L(z) = −M(z)/v(z) with v the moment the plant is given: the loop with n ticks
of delay is 1 + L(z) z⁻ⁿ = 0, a continuous latency τ multiplies L(e^{jωh}) by e^{−jωτ} (exact for whole ticks; for a
fraction of one it neglects the hold's aliasing, small below the 100-Hz Nyquist frequency). Phase margin PM at the
gain crossover ω_c; delay margin τ_m = PM / ω_c.

The measured side flies the baseline X8 alone with one tick of actuator delay (:attr:`RunConfig.actuator_delay`)
and takes the dominant frequency of ω_x after the take-off.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim.plant.airframe import DEFAULT_AIRFRAME, Airframe, load_airframe
from sim.run.config import DEFAULT_STEP

ROOT = Path(__file__).resolve().parents[2]
GAINS = ROOT / "config" / "gains" / "funnel.json"
AXES = ("roll", "pitch", "yaw")
FIGURE = ROOT / "docs" / "figures" / "latency_bode.png"
LIMIT_CYCLE_BAND = 5.0
"""Hz; the limit cycle is looked for above this (the mission's own manoeuvres are below 2 Hz)."""
N_STATES = 10
"""(φ, ω, c, v) of the plant (angle, rate, COM position and velocity of the axis the tilt drives), then the
controller's ∫angle error, ω_ref, ∫(ω_ref − ω_c), ∫(ω − ω_ref) and the reference differentiator's x1, x2."""


def delivered_moment_gain(airframe: Airframe) -> NDArray[np.float64]:
    """(roll, pitch, yaw) moment the plant delivers per unit moment the mixer allocates: the physical effectiveness
    rows times the Moore–Penrose inverse of the mixer's (the diagonal of that 4 × 4 map)."""

    def rows(position: str, c: float) -> NDArray[np.float64]:
        cols = [
            (1.0, -getattr(m, position)[1], getattr(m, position)[0], -m.spin * c)
            for m in airframe.motors
        ]
        return np.array(cols, dtype=float).T

    physical = rows("position", airframe.reaction_torque_coefficient)
    mixer = rows("mixer_position", airframe.yaw_torque_coefficient)
    gain: NDArray[np.float64] = np.diag(physical @ np.linalg.pinv(mixer))[1:]
    return gain


@dataclass(frozen=True)
class AxisLoop:
    """One axis's loop on the state x of :data:`N_STATES` (yaw: without c, v_c, x1, x2): the plant part continuous
    (ẋ_p = A_p x_p + B_p v, v the moment the plant is given), the controller's tick discrete (its states' next
    values and the moment M = C x, linear rows over x), so that any latency τ can be discretized exactly."""

    axis: str
    h: float
    plant_a: NDArray[np.float64]
    plant_b: NDArray[np.float64]
    controller_next: NDArray[np.float64]
    """The controller states' next values, rows over x (they follow the plant's in x)."""
    moment: NDArray[np.float64]

    def _discrete(
        self, latency: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int]:
        """(A, B_late, B_early, n) for τ = (n + α) h: over a tick the plant is driven by M_(k−n−1) for its first
        α h and by M_(k−n) after, x_(k+1) = A x_k + B_late M_(k−n) + B_early M_(k−n−1)."""
        from scipy.linalg import expm

        n = math.floor(latency / self.h + 1e-9)
        alpha = latency / self.h - n
        if alpha < 1e-9:
            alpha = 0.0
        m = self.plant_a.shape[0]
        size = m + self.controller_next.shape[0]

        def flow(t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            aug = np.zeros((m + 1, m + 1))
            aug[:m, :m], aug[:m, m] = self.plant_a, self.plant_b
            e = expm(aug * t)
            return e[:m, :m], e[:m, m]

        phi_h, _ = flow(self.h)
        phi_rest, gamma_rest = flow((1.0 - alpha) * self.h)
        _, gamma_first = flow(alpha * self.h)
        a = np.zeros((size, size))
        a[:m, :m] = phi_h
        a[m:] = self.controller_next
        late, early = np.zeros(size), np.zeros(size)
        late[:m] = gamma_rest
        early[:m] = phi_rest @ gamma_first
        return a, late, early, n

    def loop_gain(
        self, f_hz: NDArray[np.float64], latency: float = 0.0
    ) -> NDArray[np.complex128]:
        """L(e^{jωh}) = −C (zI − A)⁻¹ (B_late z⁻ⁿ + B_early z⁻ⁿ⁻¹) at the frequencies (Hz), with τ of latency."""
        a, late, early, n = self._discrete(latency)
        z = np.exp(2j * math.pi * np.asarray(f_hz) * self.h)
        eye = np.eye(a.shape[0])
        return np.array(
            [
                -(
                    self.moment
                    @ np.linalg.solve(
                        zi * eye - a, late * zi**-n + early * zi ** (-n - 1)
                    )
                )
                for zi in z
            ]
        )

    def crossover(self, latency: float = 0.0) -> tuple[float, float]:
        """(gain crossover frequency in Hz, phase margin in degrees): the highest |L| = 1 below Nyquist."""
        f = np.geomspace(0.01, 0.5 / self.h * 0.999, 20_000)
        g = self.loop_gain(f, latency)
        mag = np.abs(g)
        above = np.flatnonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))
        if not above.size:
            raise ValueError(f"{self.axis}: |L| never crosses 1 below Nyquist")
        i = above[-1]
        # log-linear interpolation of the crossing between the two grid points
        w = math.log(mag[i]) / (math.log(mag[i]) - math.log(mag[i + 1]))
        fc = float(f[i] * (f[i + 1] / f[i]) ** w)
        phase = float(np.degrees(np.angle(self.loop_gain(np.array([fc]), latency)[0])))
        return fc, (phase + 180.0) % 360.0

    def closed_loop_poles(self, latency: float) -> NDArray[np.complex128]:
        """Eigenvalues of the loop closed with τ of latency, the moments in flight appended to the state."""
        a, late, early, n = self._discrete(latency)
        size = a.shape[0]
        # M_k … M_(k−n−1): the moments still in flight, which the late and early inputs read
        held = n + 2
        line = np.zeros((size + held, size + held))
        line[:size, :size] = a
        line[:size, size + n] += late
        line[:size, size + n + 1] += early
        line[size, :] = self.moment @ line[:size, :]  # M_(k+1) = C x_(k+1)
        for i in range(1, held):
            line[size + i, size + i - 1] = 1.0
        poles: NDArray[np.complex128] = np.linalg.eigvals(line).astype(complex)
        return poles

    def stable(self, latency: float) -> bool:
        return bool(np.max(np.abs(self.closed_loop_poles(latency))) < 1.0)

    def delay_margin(self, resolution: float = 1e-5) -> float:
        """s of latency at which the loop first loses stability (its poles, scanned at h/20 and bisected)."""
        if not self.stable(0.0):
            return 0.0
        lo, step = 0.0, self.h / 20
        while self.stable(lo + step):
            lo += step
            if lo > 20 * self.h:
                return math.inf
        hi = lo + step
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.stable(mid) else (lo, mid)
        return lo

    def fast_mode(self, latency: float) -> tuple[float, float]:
        """(frequency Hz, damping ratio) of the least damped closed-loop mode above :data:`LIMIT_CYCLE_BAND`: the
        one a latency drives unstable (ζ < 0)."""
        poles = self.closed_loop_poles(latency)
        s = np.log(poles[np.abs(poles) > 1e-12]) / self.h
        fast = s[np.abs(s.imag) / (2 * math.pi) > LIMIT_CYCLE_BAND]
        worst = fast[np.argmax(fast.real / np.abs(fast))]
        return float(abs(worst.imag) / (2 * math.pi)), float(-worst.real / abs(worst))

    def unstable_oscillation(self, latency: float) -> tuple[float, float] | None:
        """(frequency Hz, |pole|) of the most unstable pole with τ of latency, None if stable."""
        poles = self.closed_loop_poles(latency)
        p = poles[np.argmax(np.abs(poles))]
        if abs(p) < 1.0:
            return None
        return abs(float(np.angle(p))) / (2 * math.pi * self.h), float(abs(p))


def axis_loops(
    gains: dict[str, Any],
    airframe: Airframe,
    h: float = DEFAULT_STEP,
    marker_offset: float | None = None,
) -> list[AxisLoop]:
    """The three axes' loops from a gains file's ``outer``, ``inner``, ``differentiator`` and ``vehicle`` blocks and
    the airframe; ``marker_offset`` (m, FRD z of the tracking marker from the COM) overrides the airframe's."""
    outer, inner, vehicle = gains["outer"], gains["inner"], gains["vehicle"]
    wn = gains["differentiator"]["natural_frequency"]
    zeta = gains["differentiator"]["damping_ratio"]
    g = vehicle["gravity"]
    oz = airframe.marker_offset[2] if marker_offset is None else marker_offset
    delivered = delivered_moment_gain(airframe)
    unit = np.eye(N_STATES)
    out = []
    for i, axis in enumerate(AXES):
        kpa, kia = inner["k_p_angle"][i], inner["k_i_angle"][i]
        kp, ki = inner["k_p_rate"][i], inner["k_i_rate"][i]
        kpr, kir = inner["k_p_rate_ref"][i], inner["k_i_rate_ref"][i]
        j_hat, j = vehicle["inertia"][i][i], airframe.inertia[i][i]
        phi, omega, c, v, ia, wr, ir, ie, d1, d2 = unit
        if axis == "yaw":
            ref = rate_d = acc_d = x1_dot = np.zeros(N_STATES)
        else:
            # roll: the y position loop (pitch: x, mirrored to the same signs); the marker moves with the attitude
            lateral = 1 - i  # roll ← y (outer index 1), pitch ← x (index 0)
            p_marker, v_marker = c - oz * phi, v - oz * omega
            ref = (
                -(outer["k_p"][lateral] * p_marker + outer["k_d"][lateral] * v_marker)
                / g
            )
            x1_dot = -2.0 * zeta * wn * d1 - wn * wn * d2 + ref
            rate_d, acc_d = wn * wn * d1, wn * wn * x1_dot
        angle_error = phi - ref
        omega_c = -kpa * angle_error - kia * ia + rate_d
        omega_c_dot = -kpa * (omega - rate_d) - kia * angle_error + acc_d
        r = kpr * omega_c - kir * ir + omega_c_dot
        omega_ref_dot = -kpr * wr + r
        e = omega - wr
        moment = -j_hat * (kp * e + ki * ie - omega_ref_dot)
        # the plant: φ̇ = ω, J ω̇ = g_delivered v, ċ = v_c, v̇_c = g φ (the tilted hover thrust)
        plant_a = np.zeros((4, 4))
        plant_a[0, 1] = 1.0
        plant_a[2, 3] = 1.0
        plant_a[3, 0] = g if axis != "yaw" else 0.0
        plant_b = np.array([0.0, delivered[i] / j, 0.0, 0.0])
        nxt = np.array(
            [
                ia + h * angle_error,
                wr + h * omega_ref_dot,
                ir + h * (wr - omega_c),
                ie + h * e,
                d1 + h * x1_dot,
                d2 + h * d1,
            ]
        )
        # yaw drives no position and has no reference differentiator: c, v_c, x1, x2 would be undriven integrators
        # (poles at 1), so they are left out
        keep = [0, 1, 4, 5, 6, 7] if axis == "yaw" else list(range(N_STATES))
        plant = [k for k in keep if k < 4]
        out.append(
            AxisLoop(
                axis,
                h,
                plant_a[np.ix_(plant, plant)],
                plant_b[plant],
                nxt[np.ix_([k - 4 for k in keep if k >= 4], keep)],
                moment[keep],
            )
        )
    return out


def measured_limit_cycle(
    fmu: Path,
    actuator_delay: float,
    substeps: int,
    duration: float = 5.0,
    airframe_overrides: dict[str, float] | None = None,
) -> dict[str, float]:
    """Fly the baseline X8 alone with that actuator delay; over [1 s, duration], the dominant frequency above
    :data:`LIMIT_CYCLE_BAND` of the roll moment u.moment.x, the amplitudes of that band in ω_x and u.moment.x, and
    RMS ‖e‖. ``airframe_overrides`` change the plant only (e.g. the marker moved to the COM)."""
    from sim.run.config import RunConfig
    from sim.run.master import SimulationDiverged, run_mission

    config = RunConfig(
        "nominal",
        "baseline",
        duration=duration,
        substeps=substeps,
        actuator_delay=actuator_delay,
        airframe_overrides=airframe_overrides or {},
    )
    names = ("time", "plant.omega.x", "u.moment.x", "error.norm")
    with tempfile.TemporaryDirectory(prefix="delay_margin_") as tmp:
        try:
            log = run_mission(config, fmu_path=fmu, out_dir=tmp, progress=False).log
        except SimulationDiverged as exc:
            raise RuntimeError(f"the measuring run diverged: {exc}") from exc
        cols = {n: log.column(n).copy() for n in names}
    sel = cols["time"] >= 1.0
    freqs = np.fft.rfftfreq(int(sel.sum()), d=config.step)
    band = freqs > LIMIT_CYCLE_BAND
    e = cols["error.norm"]
    out: dict[str, float] = {
        "resolution_hz": float(freqs[1]),
        "rms_e": float(np.sqrt(np.mean(e * e))),
    }
    for name, key in (("u.moment.x", "moment_x"), ("plant.omega.x", "omega_x")):
        x = cols[name][sel]
        spectrum = np.fft.rfft(x - x.mean())
        if key == "moment_x":
            k = int(np.flatnonzero(band)[np.argmax(np.abs(spectrum[band]))])
            out["frequency_hz"] = float(freqs[k])
        # the band's part of the signal (the manoeuvres filtered out), its peak
        fast = np.fft.irfft(np.where(band, spectrum, 0.0), n=x.size)
        out[f"{key}_amplitude"] = float(np.max(np.abs(fast)))
    return out


def _phase(
    f: NDArray[np.float64], g: NDArray[np.complex128], fc: float, pm: float
) -> NDArray[np.float64]:
    """The unwrapped phase (deg), shifted by whole turns so that it reads PM − 180° at the crossover."""
    phase = np.degrees(np.unwrap(np.angle(g)))
    at_fc = float(np.interp(math.log(fc), np.log(f), phase))
    turns: NDArray[np.float64] = phase + 360.0 * round((pm - 180.0 - at_fc) / 360.0)
    return turns


def figure(
    loops: Sequence[AxisLoop],
    at_com: AxisLoop,
    measured: dict[str, float] | None,
    out: Path,
) -> Path:
    """Bode plot of each axis's L, its phase with 0, 1 and 2 ticks of delay, the roll loop with the marker at the
    COM for comparison, and the measured limit cycle's frequency."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = loops[0].h
    f = np.geomspace(0.3, 0.5 / h * 0.999, 1500)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    colors = ("tab:blue", "tab:orange", "tab:green")
    for loop, color in zip(loops, colors, strict=True):
        g = loop.loop_gain(f)
        fc, pm = loop.crossover()
        ax_m.loglog(f, np.abs(g), color=color, label=f"{loop.axis}: f_c {fc:.1f} Hz, PM {pm:.0f}°, "
                    f"delay margin {1e3 * loop.delay_margin():.1f} ms")  # fmt: skip
        if loop.axis == "pitch":
            continue  # its phase lies on the roll's
        phase = _phase(f, g, fc, pm)
        for ticks, style in ((0, "-"), (1, "--"), (2, ":")):
            label = f"{loop.axis}, {ticks} tick{'' if ticks == 1 else 's'} of delay"
            ax_p.semilogx(
                f, phase - 360.0 * f * ticks * h, style, color=color, label=label
            )
    g = at_com.loop_gain(f)
    ax_m.loglog(f, np.abs(g), color="gray", lw=0.8, label=f"roll with the marker at the COM: delay margin "
                f"{1e3 * at_com.delay_margin():.1f} ms")  # fmt: skip
    ax_p.semilogx(
        f,
        _phase(f, g, *at_com.crossover()),
        color="gray",
        lw=0.8,
        label="roll, marker at the COM",
    )
    ax_m.axhline(1.0, color="black", lw=0.8)
    ax_p.axhline(-180.0, color="black", lw=0.8)
    if measured is not None:
        for ax in (ax_m, ax_p):
            ax.axvline(measured["frequency_hz"], color="tab:red", lw=1.0, ls="-.")
        ax_p.text(measured["frequency_hz"] * 1.04, -100, f"measured limit cycle,\n1 tick: "
                  f"{measured['frequency_hz']:.1f} Hz", color="tab:red", fontsize=8)  # fmt: skip
    ax_m.set_ylabel("|L(e^{jωh})|")
    ax_m.set_title(
        f"attitude loop broken at the actuator, paper gains, h = {1e3 * h:g} ms (X8 linearized at hover)",
        fontsize=10,
    )
    ax_m.legend(fontsize=8)
    ax_m.grid(alpha=0.3, which="both")
    ax_p.set_ylabel("phase of L·e^{−jωnh} (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    ax_p.set_ylim(-450, -60)
    ax_p.legend(fontsize=7, ncol=3, loc="lower left")
    ax_p.grid(alpha=0.3, which="both")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


GENERALIZED_ALPHA_LAG = 0.5
"""The simulated plant's own input lag in solver substeps: generalized-α acts a held thrust half a solver step
late (sim/plant/exudyn_plant.py, "Input lag"); a margin of the simulated loop is the model's minus that."""


def analyse(
    gains: dict[str, Any], airframe: Airframe, h: float = DEFAULT_STEP
) -> dict[str, Any]:
    """Per axis: crossover, phase margin, delay margin (the model's and the simulated plant's at 1 and 5 solver
    substeps), and the most unstable oscillation at 0, 1, 1.5 and 2 ticks of latency; the same roll loop with the
    marker at the COM."""
    out: dict[str, Any] = {
        "step": h,
        "delivered_moment_gain": delivered_moment_gain(airframe).tolist(),
    }
    loops = axis_loops(gains, airframe, h)
    at_com = axis_loops(gains, airframe, h, marker_offset=0.0)[0]
    for name, loop in [
        *((lp.axis, lp) for lp in loops),
        ("roll, marker at the COM", at_com),
    ]:
        fc, pm = loop.crossover()
        margin = loop.delay_margin()
        oscillation = {}
        for ticks in (0.0, 1.0, 1.5, 2.0):
            osc = loop.unstable_oscillation(ticks * h)
            oscillation[f"{ticks:g}"] = (
                None
                if osc is None
                else {"frequency_hz": osc[0], "pole_modulus": osc[1]}
            )
        out[name] = {
            "crossover_hz": fc,
            "phase_margin_deg": pm,
            "phase_margin_over_crossover_s": math.radians(pm) / (2 * math.pi * fc),
            "delay_margin_s": margin,
            "simulated_delay_margin_s": {
                f"substeps {n}": margin - GENERALIZED_ALPHA_LAG * h / n for n in (1, 5)
            },
            "unstable_oscillation_at_ticks": oscillation,
        }  # fmt: skip
    roll = loops[0]
    out["roll fast mode against latency"] = [
        dict(zip(("latency_s", "frequency_hz", "damping_ratio"), (tau, *roll.fast_mode(tau)), strict=True))
        for tau in (0.0005, 0.0025, 0.0045, 0.0055, 0.0065, 0.0075, 0.0105)
    ]  # fmt: skip
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m sim.analysis.delay_margin", description=__doc__.splitlines()[0]
    )
    p.add_argument(
        "--gains",
        type=Path,
        default=GAINS,
        help="gains file (default config/gains/funnel.json)",
    )
    p.add_argument(
        "--fmu",
        type=Path,
        default=ROOT / "build" / "FunnelMRAC.fmu",
        help="controller FMU for the measured limit cycle (default build/FunnelMRAC.fmu)",
    )
    p.add_argument(
        "--no-measure", action="store_true", help="the model only: fly no run"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=FIGURE,
        help=f"figure (default {FIGURE.relative_to(ROOT)})",
    )
    args = p.parse_args(argv)  # fmt: skip
    gains = json.loads(args.gains.read_text())
    airframe = load_airframe(DEFAULT_AIRFRAME)
    result = analyse(gains, airframe)
    measured = None
    if not args.no_measure:
        result["measured_one_tick"] = {
            f"substeps {n}": measured_limit_cycle(args.fmu, DEFAULT_STEP, n)
            for n in (1, 5)
        }
        # the same flight with the tracking marker at the COM (the plant only): no ω × o in the measured velocity
        at_com_plant = {f"marker_offset[{i}]": 0.0 for i in range(3)}
        result["measured_one_tick"]["substeps 1, marker at the COM"] = (
            measured_limit_cycle(
                args.fmu, DEFAULT_STEP, 1, airframe_overrides=at_com_plant
            )
        )
        result["measured_no_delay"] = {
            "substeps 1": measured_limit_cycle(args.fmu, 0.0, 1)
        }
        measured = result["measured_one_tick"]["substeps 1"]
    loops = axis_loops(gains, airframe)
    at_com = axis_loops(gains, airframe, marker_offset=0.0)[0]
    result["figure"] = str(figure(loops, at_com, measured, args.out))
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
