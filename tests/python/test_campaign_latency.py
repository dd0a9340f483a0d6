"""Latency in campaigns: the scenario's delay fields reach the run configuration, a zipped and a multi-design
spec give the intended points."""

from __future__ import annotations

from typing import Any

import pytest

from sim.campaign.scenario import Scenario, ScenarioError, scenario_from_mapping
from sim.campaign.spec import SpecError, design_points
from sim.runs import RunConfig


def test_default_scenario_sets_no_latency_and_keeps_its_identity() -> None:
    sc = Scenario()
    config = sc.mission_config("funnel")
    assert config.actuator_delay == 0.0 and config.substeps == 1
    assert "latency" not in config.parameters()
    # run ids and derived seeds of campaigns written before these fields stay what they were
    for name in (
        "actuator_delay_steps",
        "actuator_latency",
        "plant_substeps",
        "declared_latency",
    ):
        assert name not in sc.identity()


def test_latency_fields_reach_the_run_configuration() -> None:
    sc = scenario_from_mapping(
        {
            "actuator_delay_steps": 2,
            "actuator_latency": 0.003,
            "plant_substeps": 5,
            "declared_latency": 0.013,
            "delay_steps": 1,
        }
    )
    config = sc.mission_config("classical")
    assert config.substeps == 5
    assert config.actuator_delay == pytest.approx(0.013)
    assert config.input_delay_substeps == 13  # 1-ms substeps
    assert config.parameters()["latency"] == 0.013
    assert sc.true_latency == pytest.approx(0.018)  # + one tick of measurement delay
    assert "actuator_latency" in sc.identity()


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        (
            {"actuator_latency": 0.003},
            "actuator_latency = 0.003 s is not a multiple of step / plant_substeps = 0.005 s",
        ),
        ({"actuator_latency": 0.0025, "plant_substeps": 5}, "plant_substeps = 5"),
        ({"actuator_latency": 0.2}, "allowed float in [0, 0.1] s"),
        ({"declared_latency": -0.001}, "declared_latency = -0.001 is out of range"),
        ({"actuator_delay_steps": 1.0}, "actuator_delay_steps = 1.0 is not an integer"),
        ({"plant_substeps": 0}, "plant_substeps = 0 is out of range"),
    ],
)
def test_bad_latency_fields_are_refused_naming_the_field(
    values: dict[str, object], needle: str
) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_mapping(values)
    assert needle in str(exc.value)


def test_a_run_configuration_refuses_a_delay_off_its_substep_grid() -> None:
    with pytest.raises(ValueError, match="not a whole number of plant substeps"):
        RunConfig("nominal", "funnel", actuator_delay=0.0025)
    assert (
        RunConfig(
            "nominal", "funnel", actuator_delay=0.0025, substeps=2
        ).input_delay_substeps
        == 1
    )


def test_a_zipped_axis_is_varied_together_and_crossed_with_the_grid() -> None:
    points, swept = design_points(
        "spec",
        {
            "fields": {"ball_mass": [0.0, 0.53]},
            "zip": {
                "actuator_latency": [0.0, 0.005, 0.005],
                "declared_latency": [0.0, 0.0, 0.005],
            },
        },
    )
    assert swept == ["ball_mass", "actuator_latency", "declared_latency"]
    assert points == [
        {"ball_mass": b, "actuator_latency": a, "declared_latency": d}
        for b in (0.0, 0.53)
        for a, d in ((0.0, 0.0), (0.005, 0.0), (0.005, 0.005))
    ]


def test_a_list_of_designs_is_the_union_of_their_points() -> None:
    points, swept = design_points(
        "spec",
        [
            {"fields": {"ball_mass": [0.0, 0.53]}},
            {"fields": {"noise_rate": [0.01]}, "zip": {"delay_steps": [1, 2]}},
        ],
    )
    assert points == [
        {"ball_mass": 0.0},
        {"ball_mass": 0.53},
        {"noise_rate": 0.01, "delay_steps": 1},
        {"noise_rate": 0.01, "delay_steps": 2},
    ]
    assert swept == ["ball_mass", "noise_rate", "delay_steps"]


@pytest.mark.parametrize(
    ("design", "needle"),
    [
        (
            {"zip": {"delay_steps": [1, 2], "declared_latency": [0.0]}},
            "spec.design.zip: its lists are varied together and must be equally long, got delay_steps 2, "
            "declared_latency 1",
        ),
        (
            {"fields": {"delay_steps": [1]}, "zip": {"delay_steps": [1, 2]}},
            "spec.design.zip.delay_steps: already in spec.design.fields",
        ),
        (
            {"kind": "lhs", "samples": 2, "fields": {"wind_n": [0.0, 1.0]}, "zip": {"delay_steps": [1]}},
            "in a grid design only",
        ),
        ({"zip": {"declared_latency": [0.5]}}, "spec.design.zip.declared_latency"),
        ([], "an empty list of designs"),
        ([{"fields": {"ball_mass": [0.0]}}, {"fields": {}}], "spec.design[1].fields must be a non-empty"),
    ],
)  # fmt: skip
def test_bad_zip_or_design_list_is_refused(design: Any, needle: str) -> None:
    with pytest.raises(SpecError) as exc:
        design_points("spec", design)
    assert needle in str(exc.value)
