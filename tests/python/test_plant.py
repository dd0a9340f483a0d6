"""The exudyn X8 plant alone: hover, rope statics, pendulum period, motor geometry, drag, divergence.

Expected values come from the reference geometry (reference §2, §11) and from first principles, never from the
plant's own tables, so a sign or lever-arm slip in sim/plant/exudyn_plant.py or sim/plant/vehicle.py fails here.
"""

from __future__ import annotations

import logging
import math

import exudyn as exu
import numpy as np
import pytest
from exudyn.rigidBodyUtilities import EulerParameters2RotationMatrix

from sim.plant.airframe import AirframeError, load_airframe
from sim.plant.exudyn_plant import (
    MultirotorPlant,
    PlantDivergence,
    PlantInputError,
    PlantState,
    _quaternion,
)
from sim.plant.vehicle import PayloadParams, VehicleParams

G = 9.80665
H = 0.005
VEHICLE = VehicleParams()
HOVER = np.full(8, VEHICLE.mass * G / 8.0)
OV = exu.OutputVariableType

# Reference §2.2, simulator numbering: the sign of each motor's contribution to roll (u2), pitch (u3), yaw (u4).
ROLL_SIGN = (+1, +1, -1, -1, +1, +1, -1, -1)
PITCH_SIGN = (-1, +1, +1, -1, -1, +1, +1, -1)
YAW_SIGN = (-1, +1, -1, +1, +1, -1, +1, -1)
L_X, L_Y = (
    0.0881269,
    0.1083450,
)  # mixer arms, m; the physical arms differ from them by < 0.6 %
REACTION_ARM = 5e-8 / 1.4166615e-6  # K_tau / K_omega, m (§2.4)


def steps(plant: MultirotorPlant, thrusts: np.ndarray, n: int) -> PlantState:
    state = plant.state()
    for _ in range(n):
        state = plant.step(thrusts)
    return state


def test_initial_state_is_the_reference_start() -> None:
    plant = MultirotorPlant(payload=PayloadParams(elements=4))
    s = plant.state()
    assert s.time == 0.0
    np.testing.assert_allclose(s.position, [0.0293, 0.0, -0.04925], atol=1e-12)
    np.testing.assert_allclose(s.velocity, 0.0, atol=1e-12)
    np.testing.assert_allclose(s.quaternion, [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(s.omega, 0.0, atol=1e-12)
    # Ball centre 0.115 m + 0.0254 m below A = (0.0078, 0, 0.0437), rope hanging straight (§2.1 table: z 0.1841).
    assert s.ball_position is not None
    np.testing.assert_allclose(
        s.ball_position, [0.0078, 0.0, 0.0437 + 0.115 + 0.0254], atol=1e-4
    )


def test_hover_thrust_keeps_the_uav_still() -> None:
    plant = MultirotorPlant()
    s0 = plant.state()
    s = steps(plant, HOVER, 200)
    assert s.time == pytest.approx(1.0)
    assert np.abs(s.position - s0.position).max() < 1e-6
    assert np.abs(s.velocity).max() < 1e-6
    assert np.abs(s.omega).max() < 1e-9
    np.testing.assert_allclose(s.quaternion, [1.0, 0.0, 0.0, 0.0], atol=1e-9)


def test_hanging_payload_tension_equals_ball_and_rope_weight() -> None:
    payload = PayloadParams()  # the reference rope: 10 elements, EA ≈ 3.1e5 N
    plant = MultirotorPlant(payload=payload, hold_uav=True)
    s0 = plant.state()
    s = steps(plant, HOVER, 40)
    weight = (0.530 + 1150.0 * math.pi * 0.007**2 * 0.115) * G
    assert s.rope_tension == pytest.approx(weight, rel=0.02)
    assert s0.rope_tension == pytest.approx(
        weight, rel=0.02
    )  # pre-stretched: no start-up jolt
    assert s.ball_position is not None and s0.ball_position is not None
    assert np.abs(s.ball_position - s0.ball_position).max() < 1e-6


def _compound_pendulum_period(p: PayloadParams) -> float:
    """Small-swing period of rope (uniform rod) + ball rigidly clamped to its end, about a fixed pivot at A.

    The reference rope is bending-stiff (EI ≈ 3.8 N m² over 0.115 m), so rope and ball swing as one rigid body.
    """
    mu = 1150.0 * math.pi * 0.007**2
    length, r, m_ball = 0.115, 0.0254, 0.530
    m_rope = mu * length
    inertia = (
        m_rope * length**2 / 3.0 + m_ball * (length + r) ** 2 + 0.4 * m_ball * r**2
    )
    moment = (m_rope * length / 2.0 + m_ball * (length + r)) * G
    return 2.0 * math.pi * math.sqrt(inertia / moment)


def test_lateral_push_swings_the_ball_with_the_compound_pendulum_period() -> None:
    # The UAV is held fixed: the reference's ≈ 1.32 Hz is the swing about a fixed attachment; a free UAV would recoil
    # and tilt, which shortens the period and mixes in the (uncontrolled) attitude dynamics.
    payload = PayloadParams()
    plant = MultirotorPlant(payload=payload, hold_uav=True)
    expected = _compound_pendulum_period(payload)
    assert 1.0 / expected == pytest.approx(
        1.32, abs=0.02
    )  # the reference's own figure (§11)
    y0 = plant.state().ball_position[1]  # type: ignore[index]  # with a payload
    plant.set_disturbance(ball_force=(0.0, 1.0, 0.0))
    ys = [steps(plant, HOVER, 4).ball_position[1] - y0]  # type: ignore[index]  # with a payload
    plant.set_disturbance()
    for _ in range(520):
        ys.append(plant.step(HOVER).ball_position[1] - y0)  # type: ignore[index]  # with a payload
    y = np.array(ys)
    t = 4 * H + H * np.arange(len(y))
    assert (
        0.002 < np.abs(y).max() < 0.02
    )  # a small swing (≈ 1–8°), so the linear period applies
    down = np.flatnonzero((y[:-1] > 0.0) & (y[1:] <= 0.0))
    crossings = t[down] + H * y[down] / (y[down] - y[down + 1])
    assert len(crossings) >= 3
    period = float(np.mean(np.diff(crossings)))
    assert period == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize("motor", range(8))
def test_single_motor_moment_signs_and_yaw_reaction(motor: int) -> None:
    delta, n = 0.5, 4
    thrusts = HOVER.copy()
    thrusts[motor] += delta
    plant = MultirotorPlant()
    z0 = plant.state().com_position[2]
    s = steps(plant, thrusts, n)
    # Small rates: the angular momentum change J ω is the applied moment times the elapsed time.
    moment = VEHICLE.inertia_matrix @ s.omega / (n * H)
    assert np.sign(moment[0]) == ROLL_SIGN[motor]
    assert np.sign(moment[1]) == PITCH_SIGN[motor]
    assert np.sign(moment[2]) == YAW_SIGN[motor]
    assert abs(moment[0]) == pytest.approx(L_Y * delta, rel=0.01)
    assert abs(moment[1]) == pytest.approx(L_X * delta, rel=0.01)
    assert abs(moment[2]) == pytest.approx(
        REACTION_ARM * delta, rel=0.01
    )  # 0.0353 m, not the mixer's 0.01 m
    # The extra thrust points up (−z NED) through −z_body (the COM: the marker also moves with the rotation).
    assert s.com_position[2] - z0 == pytest.approx(
        -0.5 * delta / VEHICLE.mass * (n * H) ** 2, rel=0.01
    )


def test_equal_thrust_on_a_diagonal_pair_gives_pure_yaw() -> None:
    # Motors 1 and 3 sit point-symmetric about the COM and spin the same way: no roll/pitch, yaw −2·0.0353·δ.
    delta, n = 0.5, 4
    thrusts = HOVER.copy()
    thrusts[[0, 2]] += delta
    s = steps(MultirotorPlant(), thrusts, n)
    moment = VEHICLE.inertia_matrix @ s.omega / (n * H)
    assert (
        abs(moment[0]) < 1e-6 and abs(moment[1]) < 1e-6
    )  # only the tiny gyroscopic coupling of J's products
    assert moment[2] == pytest.approx(-2.0 * REACTION_ARM * delta, rel=0.01)


def test_drag_opposes_velocity_with_the_quadratic_law() -> None:
    plant = MultirotorPlant()
    push = np.array([3.0, -2.0, 0.0])
    plant.set_disturbance(uav_force=push)
    s_push = steps(plant, HOVER, 100)
    plant.set_disturbance()
    # Generalized-α carries its algorithmic acceleration across the load jump for about one step (the ≈ h/2 input
    # lag in the module docstring), so the coast is measured from the second step after the release.
    v0 = steps(plant, HOVER, 2).velocity
    assert np.linalg.norm(s_push.velocity[:2]) > 0.6
    s = steps(plant, HOVER, 40)
    accel = (s.velocity - v0) / (40 * H)
    v_mid = 0.5 * (s.velocity + v0)
    cos = (
        accel[:2] @ v_mid[:2] / (np.linalg.norm(accel[:2]) * np.linalg.norm(v_mid[:2]))
    )
    assert cos < -0.9999  # antiparallel to the horizontal velocity
    # k_d = ½ ρ S C_D = ½·1.225·0.07·1.28 (§2.5); |a| = k_d |v|² / m, horizontal only (body level).
    kd = 0.5 * 1.225 * 0.07 * 1.28
    assert np.linalg.norm(accel[:2]) == pytest.approx(
        kd * (v_mid[:2] @ v_mid[:2]) / VEHICLE.mass, rel=0.02
    )
    assert abs(accel[2]) < 1e-9


@pytest.mark.parametrize("bad", [math.nan, math.inf, -1.0, 1e6])
def test_invalid_thrust_is_refused_before_stepping_with_the_time(bad: float) -> None:
    plant = MultirotorPlant()
    steps(plant, HOVER, 2)
    before = plant.state()
    thrusts = HOVER.copy()
    thrusts[5] = bad
    with pytest.raises(PlantDivergence, match=r"t = 0\.01 s.*motor 6") as info:
        plant.step(thrusts)
    assert isinstance(info.value, PlantInputError) and isinstance(
        info.value, ValueError
    )
    assert info.value.time == pytest.approx(0.01)
    assert info.value.cause == PlantDivergence.INVALID_THRUST
    # Nothing was lost: the plant is where it was and steps on normally.
    assert plant.state() is before
    assert plant.step(HOVER).time == pytest.approx(0.015)


def test_wrong_thrust_shape_is_a_clear_value_error() -> None:
    with pytest.raises(ValueError, match="8 numbers"):
        MultirotorPlant().step([1.0] * 7)


def test_rope_overstretch_raises_divergence_with_time_and_cause() -> None:
    # A soft rope (EA ≈ 770 N) hangs at 0.7 % strain; a 100 N downward pull on the ball from t = 0.05 s stretches it
    # past the 5 % bound.
    plant = MultirotorPlant(
        payload=PayloadParams(elements=4, youngs_modulus=5e6), hold_uav=True
    )
    steps(plant, HOVER, 10)
    plant.set_disturbance(ball_force=(0.0, 0.0, 100.0))
    with pytest.raises(
        PlantDivergence, match=r"diverged at t = 0\.0[5-9]\d* s: rope end-to-end strain"
    ) as info:
        steps(plant, HOVER, 40)
    assert info.value.cause == PlantDivergence.ROPE_STRETCH
    assert 0.05 < info.value.time < 0.1


def test_step_and_run_agree() -> None:
    payload = PayloadParams(elements=4)

    def controller(s: PlantState) -> np.ndarray:
        # A little roll command so that the rope and ball actually move.
        t = np.full(8, (VEHICLE.mass + payload.total_mass) * G / 8.0)
        t[[0, 1, 4, 5]] += 0.05 * math.cos(8.0 * s.time)
        return t

    a = MultirotorPlant(payload=payload)
    for _ in range(60):
        a.step(controller(a.state()))
    b = MultirotorPlant(payload=payload)
    b.run(60, controller)
    sa, sb = a.state(), b.state()
    assert sa.time == sb.time == pytest.approx(0.3)
    assert np.abs(sa.omega).max() > 0.05
    np.testing.assert_allclose(sa.position, sb.position, atol=1e-7)
    np.testing.assert_allclose(sa.omega, sb.omega, atol=1e-6)
    # ignored by mypy below: with a payload
    np.testing.assert_allclose(sa.ball_position, sb.ball_position, atol=1e-7)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"step": 0.0}, "step must be"),
        ({"substeps": 0}, "substeps must be"),
        ({"spectral_radius": 1.5}, "spectral_radius must"),
        ({"max_motor_thrust": -1.0}, "max_motor_thrust must"),
    ],
)
def test_bad_plant_settings_name_the_setting(
    kwargs: dict[str, float], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        MultirotorPlant(**kwargs)  # type: ignore[arg-type]  # bad settings on purpose


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"elements": 0}, r"PayloadParams\.elements must be an integer >= 1"),
        ({"ball_mass": -0.5}, r"PayloadParams\.ball_mass must be a finite number > 0"),
        ({"youngs_modulus": math.nan}, r"PayloadParams\.youngs_modulus"),
    ],
)
def test_bad_payload_parameters_name_the_field(
    kwargs: dict[str, float], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        PayloadParams(**kwargs)  # type: ignore[arg-type]  # bad settings on purpose


def test_bad_inertia_is_refused() -> None:
    # the plant's own check: numbers it can compute with
    with pytest.raises(
        ValueError, match=r"VehicleParams\.inertia\[1\] must be 3 finite numbers"
    ):
        VehicleParams(inertia=((1.0, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, 1.0)))
    # a vehicle's rules are the airframe's: the core refuses an asymmetric one on the plant's way in
    with pytest.raises(AirframeError, match=r"`inertia`: must be symmetric"):
        VehicleParams.from_airframe(load_airframe("x8", {"inertia[0][1]": 0.1}))


def _rolling_thrust(payload: PayloadParams) -> np.ndarray:
    t = np.full(8, (VEHICLE.mass + payload.total_mass) * G / 8.0)
    t[[0, 1, 4, 5]] += 0.3  # left motors: a steady roll that swings the ball
    return t


def test_solver_failure_in_step_raises_divergence_and_keeps_the_last_good_state() -> (
    None
):
    # A 0.1 s communication step cannot follow the stiff rope and the freely turning (pinned) ball through a roll:
    # Newton fails even with cut steps (at t = 1.6 s with exudyn 1.13.6). The clamped ball on the UAV's Lie-group
    # node no longer fails there: it overstretches the rope at 0.1 s and flies through at 0.05 and 0.2 s.
    payload = PayloadParams(clamped=False)
    plant = MultirotorPlant(payload=payload, step=0.1)
    thrusts = _rolling_thrust(payload)
    with pytest.raises(
        PlantDivergence, match=r"diverged at t = [\d.]+ s: the step to t"
    ) as info:
        for _ in range(25):
            plant.step(thrusts)
    err = info.value
    assert err.cause == PlantDivergence.SOLVER
    assert f"t = {err.time:.6g} s" in str(err)
    last = plant.state()
    assert last.time == pytest.approx(err.time)
    # The last state handed out passed the plant's own checks (finite, rope within its strain bound).
    assert np.isfinite(last.position).all() and last.rope_stretch is not None
    assert abs(last.rope_stretch - 1.0) < 0.05
    with pytest.raises(RuntimeError, match="cannot step on after diverging"):
        plant.step(thrusts)


def test_a_newton_failure_in_run_is_rescued_by_a_restart_and_counted(
    caplog: pytest.LogCaptureFixture,
) -> None:
    # SolveDynamic fails the second 0.1-s step of the roll (at t = 0.1 s with exudyn 1.13.6); restarted from that
    # step's start on the per-step solver, the flight goes on to the end.
    payload = PayloadParams()
    plant = MultirotorPlant(payload=payload, step=0.1)
    thrusts = _rolling_thrust(payload)
    seen: list[float] = []

    def controller(state: PlantState) -> np.ndarray:
        seen.append(state.time)
        return thrusts

    with caplog.at_level(logging.WARNING, logger="sim.plant.exudyn_plant"):
        plant.run(10, controller)
    assert plant.time == pytest.approx(1.0)
    # the controller was asked once per step, the rescued step's thrusts were not asked for twice
    assert seen == pytest.approx([0.1 * k for k in range(10)])
    assert [r.action for r in plant.retries] == ["restart"]
    retry = plant.retries[0]
    assert 0.0 < retry.time < 1.0 and "retried from there" in retry.detail
    assert any("restart" in m and f"{retry.time:.6g}" in m for m in caplog.messages)


def test_a_step_that_no_rescue_solves_ends_the_run_as_a_solver_failure() -> None:
    # The pinned ball's roll at 0.1-s steps (the step driver's case above) defeats restarts and looser tolerances.
    payload = PayloadParams(clamped=False)
    plant = MultirotorPlant(payload=payload, step=0.1)
    thrusts = _rolling_thrust(payload)
    with pytest.raises(PlantDivergence, match=r"diverged at t = [\d.]+ s") as info:
        plant.run(25, lambda s: thrusts)
    err = info.value
    assert err.cause == PlantDivergence.SOLVER
    assert "10, 100× the Newton tolerance" in str(err)
    actions = [r.action for r in plant.retries]
    assert actions[-3:] == ["restart", "relaxed_tolerance", "relaxed_tolerance"]
    assert plant.retries[-1].time >= err.time


def test_a_flight_that_never_fails_takes_no_retry() -> None:
    plant = MultirotorPlant(payload=PayloadParams())
    hover = np.full(8, (VEHICLE.mass + PayloadParams().total_mass) * G / 8.0)
    plant.run(40, lambda s: hover)
    stepped = MultirotorPlant(payload=PayloadParams())
    for _ in range(40):
        stepped.step(hover)
    assert plant.retries == [] and stepped.retries == [] and stepped.reduced_steps == 0


def test_newton_tolerance_is_loosened_for_stiff_elements_and_the_clamped_ball() -> None:
    # EI/l_e³: reference rope 2.5e6 N/m at 10 elements (exudyn's 1e-8 works), 2.0e7 at 20 (1e-8 stalls); the clamped
    # ball's auxiliary coordinates stall 1e-8 too (sim/plant/exudyn_plant.py, "Newton tolerance").
    assert MultirotorPlant().newton_tolerance == 1e-8
    assert MultirotorPlant(payload=PayloadParams(elements=10)).newton_tolerance == 1e-7
    pinned = PayloadParams(elements=10, clamped=False)
    assert MultirotorPlant(payload=pinned).newton_tolerance == 1e-8
    assert MultirotorPlant(payload=PayloadParams(elements=20)).newton_tolerance == 1e-6
    soft = PayloadParams(elements=40, youngs_modulus=2e7, clamped=False)
    assert MultirotorPlant(payload=soft).newton_tolerance == 1e-8
    assert MultirotorPlant(newton_tolerance=1e-5).newton_tolerance == 1e-5


def test_quaternion_is_body_to_ned_and_marker_velocity_matches_its_motion() -> None:
    # Extra thrust on the left motors rolls the vehicle right (φ > 0): its body z axis (down) then leans toward −y.
    thrusts = HOVER.copy()
    thrusts[[0, 1, 4, 5]] += 0.2
    plant = MultirotorPlant()
    states = [plant.state()] + [plant.step(thrusts) for _ in range(40)]
    s = states[-1]
    w, x, y, z = s.quaternion
    assert math.sqrt(w * w + x * x + y * y + z * z) == pytest.approx(1.0, abs=1e-9)
    assert s.omega[0] > 0.0 and x > 0.0  # roll rate and roll angle agree in sign
    down_y = 2.0 * (
        y * z - w * x
    )  # NED y of the body z axis, row 2 column 3 of R(q), body → NED
    # Not a pure roll: the J_xz product of inertia adds a little yaw, hence rel=1e-3.
    assert down_y == pytest.approx(-math.sin(2.0 * math.atan2(x, w)), rel=1e-3)
    # p, v are those of the tracking marker, offset from the COM: its velocity includes ω × r.
    p = np.array([st.position for st in states])
    v = np.array([st.velocity for st in states])
    np.testing.assert_allclose((p[2:] - p[:-2]) / (2 * H), v[1:-1], atol=2e-4)
    assert (
        np.abs(s.velocity - (s.com_position - states[-2].com_position) / H).max() > 1e-3
    )


@pytest.mark.parametrize("substeps", [1, 4])
def test_held_thrust_step_lags_by_half_a_solver_step(substeps: int) -> None:
    # Generalized-α carries the old acceleration into the first step after a load jump (module docstring).
    plant = MultirotorPlant(substeps=substeps)
    steps(plant, HOVER, 20)
    z0 = plant.state().com_position[2]
    s = steps(plant, HOVER + 1.0 / 8.0, 100)
    accel, duration = -1.0 / VEHICLE.mass, 100 * H
    delay = duration - math.sqrt(2.0 * (s.com_position[2] - z0) / accel)
    assert delay == pytest.approx(H / (2 * substeps), rel=0.05)


@pytest.mark.parametrize("delay", [0, 1, 3, 5, 7])
def test_an_input_delay_switches_each_thrust_in_that_many_substeps_late(
    delay: int,
) -> None:
    # The thrust step commanded at t_k = 0.1 s acts from t_k + delay·h/5 (plus generalized-α's h/10 lag, as above);
    # the controller is still called once per step with the start-of-step state.
    plant = MultirotorPlant(substeps=5)
    seen: list[float] = []

    def controller(state: PlantState) -> np.ndarray:
        seen.append(state.time)
        return HOVER + (1.0 / 8.0 if state.time >= 20 * H - 1e-12 else 0.0)

    plant.run(120, controller, input_delay=delay)
    np.testing.assert_allclose(seen, np.arange(120) * H, atol=1e-12)
    dz = plant.state().com_position[2] - VEHICLE.initial_com_position[2]
    onset = 120 * H - math.sqrt(2.0 * dz / (-1.0 / VEHICLE.mass))
    assert onset - 20 * H == pytest.approx(delay * H / 5 + H / 10, abs=2e-5)


def test_an_input_delay_of_whole_steps_is_the_thrust_sequence_shifted() -> None:
    """Two steps late = the same thrusts, the first one held two steps longer: bit for bit."""
    rng = np.random.default_rng(3)
    u = [HOVER + rng.normal(0.0, 0.05, 8) for _ in range(40)]
    late, shifted = MultirotorPlant(substeps=2), MultirotorPlant(substeps=2)
    late.run(40, lambda s: u[round(s.time / H)], input_delay=4)
    shifted.run(40, lambda s: u[max(0, round(s.time / H) - 2)])
    np.testing.assert_array_equal(late.state().pack(), shifted.state().pack())


def test_a_rescued_run_keeps_its_input_delay_of_whole_steps() -> None:
    """The rolling flight's Newton failure at t = 0.1 s (above), flown two steps late: after the rescue the thrusts
    still arrive two steps late, bit for bit the shifted sequence's flight (which fails and is rescued the same)."""
    payload = PayloadParams()
    roll = _rolling_thrust(payload)
    u = [roll + 0.01 * k for k in range(8)]
    late, shifted = (
        MultirotorPlant(payload=payload, step=0.1),
        MultirotorPlant(payload=payload, step=0.1),
    )
    late.run(8, lambda s: u[round(s.time / 0.1)], input_delay=2)
    shifted.run(8, lambda s: u[max(0, round(s.time / 0.1) - 2)])
    assert [r.action for r in late.retries] == ["restart"]
    np.testing.assert_array_equal(late.state().pack(), shifted.state().pack())


@pytest.mark.parametrize(("delay", "n"), [(2, 2), (4, 3), (5, 3)])
def test_a_rescued_run_switches_each_thrust_in_at_its_substep(
    delay: int, n: int
) -> None:
    # 0.3-s steps of 3 substeps: the roll fails in substep 1 (t = 0.1 s) of step 0, whose thrust is due in substep
    # 2 (delay 2: before it switched in), 1 (delay 4: after) or in step 1 (delay 5). Rescued, each later thrust u_k
    # must still act from t_k + delay · 0.1 s (the coarse step overstretches the rope by t = 0.9 s at delay 2).
    payload = PayloadParams()
    roll = _rolling_thrust(payload)
    plant = MultirotorPlant(payload=payload, step=0.3, substeps=3)
    since: dict[int, float] = {}
    apply = plant._apply_loads

    def recorded(thrusts: list[float]) -> None:
        # outside SolveDynamic (after the rescue) the current time is the time the loads act from
        now = plant._mbs.systemData.GetTime(exu.ConfigurationType.Current)
        since.setdefault(round((thrusts[7] - roll[7]) / 0.01), now)
        apply(thrusts)

    plant._apply_loads = recorded  # type: ignore[method-assign]  # a recording stand-in
    plant.run(
        n,
        lambda s: roll + np.r_[np.zeros(7), 0.01 * round(s.time / 0.3)],
        input_delay=delay,
    )
    assert [(r.action, round(r.time, 9)) for r in plant.retries] == [("restart", 0.1)]
    late = {k: t for k, t in since.items() if k > 0}
    due = {k: 0.3 * k + 0.1 * delay for k in range(1, n)}
    assert late == pytest.approx({k: t for k, t in due.items() if t < 0.3 * n})


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_a_bad_input_delay_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="input_delay must be an integer >= 0"):
        MultirotorPlant().run(2, lambda s: HOVER, input_delay=bad)  # type: ignore[arg-type]  # bad on purpose


def _tilting_flight_with_payload(n: int = 60, clamped: bool = True) -> MultirotorPlant:
    # Uneven thrust rolls and yaws the vehicle and swings the ball, so every term of the marker kinematics is non-zero.
    payload = PayloadParams(elements=4, clamped=clamped)
    thrusts = np.full(8, (VEHICLE.mass + payload.total_mass) * G / 8.0)
    thrusts[[0, 1, 4, 5]] += 0.15
    thrusts[[1, 3]] += 0.1
    plant = MultirotorPlant(payload=payload)
    plant.run(n, lambda s: thrusts)
    return plant


def test_state_reading_matches_exudyns_own_kinematics() -> None:
    # sim.plant.exudyn_plant computes p = c + R o and v = v_c + R (ω × o) itself on floats; exudyn's body outputs are
    # the reference.
    plant = _tilting_flight_with_payload()
    s, mbs = plant.state(), plant._mbs
    off = list(VEHICLE.marker_offset)
    assert np.abs(s.omega).max() > 0.05 and s.quaternion[1] > 1e-3  # it really rotates
    for got, what in ((s.position, OV.Position), (s.velocity, OV.Velocity)):
        want = mbs.GetObjectOutputBody(plant._uav_body, what, off)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    a = mbs.GetNodeOutput(plant._rope_nodes[0], OV.Position)
    b = mbs.GetNodeOutput(plant._rope_nodes[-1], OV.Position)
    assert s.rope_stretch == pytest.approx(
        float(np.linalg.norm(np.asarray(b) - np.asarray(a))) / 0.115, rel=1e-14
    )
    assert s.rope_tension == pytest.approx(5.4, abs=1.0)


def test_non_finite_state_is_refused_with_the_cause() -> None:
    plant = MultirotorPlant()
    steps(plant, HOVER, 2)
    q = plant._mbs.systemData.GetODE2Coordinates()
    q[1] = math.nan
    plant._mbs.systemData.SetODE2Coordinates(q)
    with pytest.raises(PlantDivergence, match="no longer finite") as info:
        plant._read_state()
    assert info.value.cause == PlantDivergence.NON_FINITE


def test_quaternion_from_the_rotation_matrix_takes_the_sign_nearer_the_previous_one() -> (
    None
):
    rng = np.random.default_rng(7)
    # random rotations, plus the four branches' worst cases: 180° about each axis and the identity
    qs = [q / np.linalg.norm(q) for q in rng.normal(size=(2000, 4))]
    qs += [np.array(q, dtype=float) for q in np.eye(4)]
    for q in qs:
        for near in (q, -q):
            rotation = EulerParameters2RotationMatrix(q).ravel().tolist()
            got = np.array(_quaternion(rotation, tuple(near)))
            assert np.allclose(got, near, atol=1e-12), (q, near, got)
    assert all(
        math.isnan(c) for c in _quaternion([math.nan] + [0.0] * 8, (1.0, 0.0, 0.0, 0.0))
    )
    assert all(
        math.isnan(c)
        for c in _quaternion([math.inf, -math.inf] + [0.0] * 7, (1.0, 0.0, 0.0, 0.0))
    )


def test_the_quaternion_stays_continuous_through_a_half_turn_of_yaw() -> None:
    # Yawing through ±180° (the mission does): integrated Euler parameters pass to w < 0 continuously, and so
    # must the quaternion read from the Lie-group node's rotation matrix.
    plant = MultirotorPlant(step=0.005)
    hover = plant.vehicle.mass * plant.vehicle.gravity / len(plant.vehicle.spin)
    yawing = [hover * (1.0 + 0.02 * s) for s in plant.vehicle.spin]
    previous = plant.state().quaternion
    for _ in range(2000):
        q = plant.step(yawing).quaternion
        assert float(np.dot(q, previous)) > 0.99, (plant.time, previous, q)
        previous = q
    assert previous[0] < 0.0, "the test must yaw beyond 180°"


@pytest.mark.parametrize("payload", [None, PayloadParams()])
def test_a_state_is_one_packed_vector_with_its_fields_as_views(
    payload: PayloadParams | None,
) -> None:
    plant = MultirotorPlant(payload=payload, hold_uav=payload is not None)
    s = steps(plant, HOVER, 3)
    assert s.packed is not None and s.pack() is s.packed
    fields = (s.position, s.velocity, s.quaternion, s.omega, s.com_position)
    arrays = (*fields, *(() if s.ball_position is None else (s.ball_position,)))
    assert all(np.shares_memory(a, s.packed) for a in arrays)
    # the same state built from its fields packs to the same values
    position, velocity, quaternion, omega, com = (a.copy() for a in fields)
    copied = PlantState(
        s.time,
        position,
        velocity,
        quaternion,
        omega,
        com,
        None if s.ball_position is None else s.ball_position.copy(),
        s.rope_tension,
        s.rope_stretch,
    )
    assert copied.packed is None
    assert copied.pack().tobytes() == s.packed.tobytes()
    assert s.packed.shape == ((17,) if payload is None else (22,))
