"""The scenario's physical models on their own: Dryden gust variance, wind through the drag law, sensor delay and
noise, the motor fault, the velocity impulse, and field validation."""

from __future__ import annotations

import numpy as np
import pytest

from sim.campaign.hooks import ScenarioModels, Sensor
from sim.campaign.scenario import Scenario, ScenarioError, scenario_from_mapping
from sim.campaign.wind import dryden_gusts
from sim.plant.exudyn_plant import MultirotorPlant
from sim.plant.vehicle import VehicleParams


def test_dryden_gusts_have_the_requested_rms_and_are_seeded() -> None:
    g = dryden_gusts(200_000, 0.005, 1.5, 3.0, 1.0, seed=5)
    # low altitude: σ_u = σ_v = 1.5, σ_w = σ_u (0.177 + 0.000823 h)^0.4 at h = 10 ft
    expected = np.array([1.5, 1.5, 1.5 * (0.177 + 0.00823) ** 0.4])
    np.testing.assert_allclose(g.std(axis=0), expected, rtol=0.2)
    np.testing.assert_array_equal(
        g, dryden_gusts(200_000, 0.005, 1.5, 3.0, 1.0, seed=5)
    )
    assert not np.array_equal(g, dryden_gusts(200_000, 0.005, 1.5, 3.0, 1.0, seed=6))


def test_wind_pushes_a_hovering_vehicle_downwind() -> None:
    hover = [VehicleParams().weight / 8] * 8
    drift = {}
    for wind in (None, 5.0):
        air = None if wind is None else (lambda _t, w=wind: (w, 0.0, 0.0))
        plant = MultirotorPlant(air_velocity=air)
        for _ in range(100):
            s = plant.step(hover)
        drift[wind] = float(s.velocity[0])
    assert abs(drift[None]) < 1e-6
    assert drift[5.0] > 0.05  # drag on the air-relative velocity pushes north


def test_sensor_delay_and_noise() -> None:
    sc = Scenario(delay_steps=2, noise_position=0.1)
    s = Sensor(sc)
    meas = [np.full(13, float(k)) for k in range(5)]
    out = [s(0.005 * k, m) for k, m in enumerate(meas)]
    np.testing.assert_allclose(
        out[4][3:], meas[2][3:]
    )  # velocity etc. delayed 2 steps, no noise
    np.testing.assert_allclose(
        out[0][3:], meas[0][3:]
    )  # before n steps: the first measurement
    assert 0.0 < np.abs(out[4][:3] - meas[2][:3]).max() < 1.0
    again = Sensor(sc)
    np.testing.assert_array_equal(again(0.0, meas[0]), out[0])  # seeded


def test_motor_fault_scales_one_motor_from_its_time() -> None:
    sc = Scenario(
        ball_mass=0.0,
        motor_fault_index=3,
        motor_fault_efficiency=0.25,
        motor_fault_time=1.0,
    )
    m = ScenarioModels(sc)
    plant = m.build_plant(sc.mission_config("funnel"))
    t = np.full(8, 4.0)
    np.testing.assert_array_equal(m.actuate(0.5, t), t)
    assert plant.efficiency == (1.0,) * 8
    after = m.actuate(1.0, t)
    # the plant delivers k T from the fault on; the controller's command (and the log) is untouched
    assert plant.efficiency == (1.0, 1.0, 0.25, 1.0, 1.0, 1.0, 1.0, 1.0)
    np.testing.assert_array_equal(after, t)
    assert np.all(t == 4.0)


def test_a_fault_from_t0_is_the_airframe_efficiency() -> None:
    sc = Scenario(motor_fault_index=2, motor_fault_efficiency=0.0, motor_fault_time=0.0)
    config = sc.mission_config("funnel")
    assert config.airframe_overrides == {"motors[1].efficiency": 0.0}
    plant = ScenarioModels(sc).build_plant(config)
    assert plant.efficiency == (1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)


@pytest.mark.parametrize("ball_mass", [0.0, 0.53])
def test_velocity_offset_is_reached_after_the_first_steps(ball_mass: float) -> None:
    sc = Scenario(ball_mass=ball_mass, offset_vn=0.5)
    m = ScenarioModels(sc)
    plant = m.build_plant(sc.mission_config("funnel"))
    hover = np.full(8, (VehicleParams().weight + 9.80665 * ball_mass) / 8)
    v = []
    for k in range(6):
        v.append(float(plant.step(m.actuate(0.005 * k, hover)).velocity[0]))
    np.testing.assert_allclose(v[1:], 0.5, rtol=0.02)


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        ({"ball_mas": 1.0}, "unknown scenario field 'ball_mas'"),
        (
            {"ball_mass": 2.5},
            "ball_mass = 2.5 is out of range; allowed float in [0, 2] kg",
        ),
        ({"delay_steps": 1.5}, "delay_steps = 1.5 is not an integer"),
        ({"wind_n": True}, "wind_n = True is not a number"),
        ({"duration": 0.01, "step": 0.02}, "shorter than step"),
    ],
)
def test_bad_fields_name_field_value_and_range(
    values: dict[str, object], needle: str
) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_mapping(values)
    assert needle in str(exc.value)


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_help_of_campaign_commands(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from sim import cli

    with pytest.raises(SystemExit) as exc:
        cli.main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for option in (
        "--workers",
        "--scheduler",
        "--tls-ca-file",
        "--tls-cert",
        "--tls-key",
        "--out",
    ):
        assert option in out


def test_the_docs_field_table_is_generated_from_the_scenario_fields() -> None:
    """docs/campaigns.md's "all fields" table is what sim.campaign.scenario generates from the fields' declarations
    (as modelDescription.xml and fmu/README.md's interface table are the variable table's)."""
    from sim.campaign.scenario import (
        FIELDS,
        FIELDS_DOC,
        fields_table,
        with_fields_table,
    )

    text = FIELDS_DOC.read_text()
    assert with_fields_table(text) == text, (
        f"{FIELDS_DOC}'s scenario field table is stale: run `python -m sim.campaign.scenario`"
    )
    table = fields_table()
    assert [line.split("`")[1] for line in table.splitlines()[2:]] == list(FIELDS)
    assert "| `ball_mass` | kg | 0 … 2 | 0.53 | slung ball;" in table
    # the check can fail: an edited row is regenerated, a page without the markers is refused
    edited = text.replace(
        "| `ball_mass` | kg | 0 … 2 | 0.53 |", "| `ball_mass` | kg | 0 … 3 | 0.53 |"
    )
    assert edited != text and with_fields_table(edited) == text
    with pytest.raises(ValueError, match="BEGIN scenario fields"):
        with_fields_table("no table here")
