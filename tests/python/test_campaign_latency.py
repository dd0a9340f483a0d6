"""Latency in campaigns: the scenario's delay fields reach the run configuration, a zipped and a multi-design
spec give the intended points, and the summary's delay margin and wrong-declaration table read the rows right."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from sim.campaign.scenario import Scenario, ScenarioError, scenario_from_mapping
from sim.campaign.spec import SpecError, design_points, load_campaign
from sim.campaign.summary import latency_margins, write_summary
from sim.run.config import RunConfig

REPO = Path(__file__).resolve().parents[2]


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


def test_every_wrong_declaration_of_the_latency_campaign_has_its_neighbours() -> None:
    """Each run declaring a wrong latency is read against the same condition declared right and not declared:
    those runs must be in the campaign too."""
    c = load_campaign(REPO / "config" / "campaigns" / "latency.toml", b"fmu")
    assert all(t.scenario["plant_substeps"] == 5 for t in c.tasks)
    latencies = {t.scenario["actuator_latency"] for t in c.tasks}
    assert {round(0.001 * i, 3) for i in range(13)} <= latencies  # the 1-ms grid
    assert {"actuator_latency", "declared_latency", "delay_steps"} <= set(c.swept)

    def key(sc: dict[str, Any], declared: float) -> tuple[Any, ...]:
        others = {k: v for k, v in sc.items() if k not in ("declared_latency", "seed")}
        return (*sorted(others.items()), declared)

    have = {
        (t.controller, key(dict(t.scenario), t.scenario["declared_latency"]))
        for t in c.tasks
    }
    wrong = [
        t
        for t in c.tasks
        if t.scenario["declared_latency"]
        and abs(t.scenario["declared_latency"] - Scenario(**t.scenario).true_latency)
        > 1e-12
    ]
    assert (
        len(wrong) == 3 * 6
    )  # 3 controllers × (declared, true) = (5, 0), (5, 10), (10, 5), without and with noise
    for t in wrong:
        sc = dict(t.scenario)
        true = Scenario(**sc).true_latency
        assert (t.controller, key(sc, true)) in have
        assert (t.controller, key(sc, 0.0)) in have


def _row(
    controller: str,
    latency: float,
    declared: float = 0.0,
    rms: float = 0.05,
    status: str = "completed",
    c5: int = 0,
    ball: float = 0.0,
    delay_steps: int = 0,
) -> dict[str, Any]:
    return {
        "run_id": f"{controller}-{latency}-{declared}-{ball}-{delay_steps}",
        "scenario_id": f"{latency}-{declared}-{ball}-{delay_steps}",
        "controller": controller,
        "point": 0,
        "status": status,
        "cause": "" if status == "completed" else "below_floor",
        "stop_time": math.nan if status == "completed" else 3.5,
        "message": "",
        "rms_e": rms if status == "completed" else 9.0,
        "l2_e": rms,
        "max_e": rms,
        "rms_user_e": rms,
        "min_H": 0.1,
        "max_rope_tension": math.nan,
        "c5_violations": c5,
        "c5_margin_min": 0.1 if not c5 else -0.1,
        "saturated_fraction": 0.0,
        "saturated_fraction_after_transient": 0.0,
        "sc.step": 0.005,
        "sc.ball_mass": ball,
        "sc.seed": hash((latency, declared)) % 1000,
        "sc.delay_steps": delay_steps,
        "sc.actuator_delay_steps": 0,
        "sc.actuator_latency": latency,
        "sc.declared_latency": declared,
    }


def test_the_margin_is_the_last_latency_before_the_first_failure() -> None:
    rows = [
        _row("classical", 0.0, rms=0.03),
        _row("classical", 0.001, rms=0.04),
        _row(
            "classical", 0.002, rms=0.07
        ),  # 2.3× the zero-latency run: no longer flies
        _row("classical", 0.003, rms=0.05),  # flies again, does not extend the margin
        _row("classical", 0.004, status="diverged"),
        _row("funnel", 0.0),
        _row("funnel", 0.001, c5=3),  # C5 violated: lost for the funnel
        _row("funnel", 0.001, declared=0.001),
        _row("funnel", 0.002, declared=0.002),
    ]
    lat = latency_margins(rows)
    assert lat is not None
    by = {(m["controller"], m["mode"]): m for m in lat["margins"]}
    c = by[("classical", "uncompensated")]
    assert c["margin"] == 0.001 and c["first_failure"]["latency"] == 0.002
    assert "2.33× the zero-latency run's" in c["first_failure"]["why"]
    assert c["flies_beyond"] == [0.003]
    f = by[("funnel", "uncompensated")]
    assert f["margin"] == 0.0 and f["first_failure"]["why"] == "C5 violated"
    comp = by[("funnel", "compensated")]
    assert comp["margin"] == 0.002 and comp["first_failure"] is None
    assert ("classical", "compensated") not in by  # nothing declared for classical


def test_a_plant_failure_neither_ends_nor_extends_the_margin() -> None:
    rows = [
        _row("classical", 0.0, rms=0.03),
        _row("classical", 0.001, rms=0.04),
        # the solver's failure, not the controller's
        _row("classical", 0.002, status="plant_failure"),
        _row("classical", 0.003, rms=0.05),
        _row("classical", 0.004, status="diverged"),
    ]
    lat = latency_margins(rows)
    assert lat is not None
    (m,) = lat["margins"]
    assert m["margin"] == 0.003 and m["first_failure"]["latency"] == 0.004
    assert m["flies_beyond"] == []
    (lost,) = [p for p in m["series"] if p["latency"] == 0.002]
    assert not lost["flies"] and lost["why"].startswith("plant_failure 3.5 s")


def test_each_wrong_declaration_is_shown_beside_the_right_and_the_missing_one() -> None:
    rows = [
        _row("funnel", 0.0, ball=0.53, rms=0.06),
        _row("funnel", 0.005, ball=0.53, status="diverged"),
        _row("funnel", 0.005, declared=0.005, ball=0.53, rms=0.07),
        _row("funnel", 0.005, declared=0.010, ball=0.53, rms=0.2),
        _row("funnel", 0.0, declared=0.005, ball=0.53, rms=0.08),
        _row("funnel", 0.0),
        _row("funnel", 0.0, delay_steps=1, declared=0.005, rms=0.06),
    ]
    lat = latency_margins(rows)
    assert lat is not None
    wrong = {
        (w["condition"], w["true"], w["declared"]): w for w in lat["declared_wrong"]
    }
    w = wrong[("ball_mass 0.53", 0.005, 0.010)]
    assert not w["flies"] and w["rms_ratio"] == pytest.approx(0.2 / 0.06)
    assert w["declared_right"] == "0.07" and w["declared_none"] == "diverged 3.5 s"
    assert wrong[("ball_mass 0.53", 0.0, 0.005)]["flies"]
    # a tick of measurement delay declared as such is right, not wrong
    assert ("ball_mass 0", 0.005, 0.005) not in wrong
    assert lat["margins"][0]["condition"] in ("ball_mass 0", "ball_mass 0.53")


def test_the_summary_has_the_margin_tables_and_figure(tmp_path: Path) -> None:
    rows = [
        _row("baseline", 0.0, rms=0.03),
        _row("baseline", 0.005, rms=0.04),
        _row("baseline", 0.005, declared=0.010, rms=0.05),
        _row("baseline", 0.010, status="diverged"),
    ]
    md, _ = write_summary(tmp_path, "lat", rows, ["actuator_latency"], figures=True)
    text = md.read_text()
    assert "## Latency: the delay margin" in text
    assert (
        "| baseline | as in [base] | actuator | uncompensated | ≥ 5, < 10 |" in text
    )  # a 5-ms grid
    assert "## Declared ≠ true latency" in text
    assert "| baseline | as in [base] | actuator | 10 | 5 | yes |" in text
    assert (tmp_path / "figures" / "latency_margin.png").is_file()
    assert json.loads((tmp_path / "summary.json").read_text())["latency"]["margins"]


def test_a_campaign_without_latency_gets_no_margin_section(tmp_path: Path) -> None:
    rows = [_row("funnel", 0.0), _row("funnel", 0.0, ball=0.53)]
    assert latency_margins(rows) is None
    md, comp = write_summary(tmp_path, "plain", rows, ["ball_mass"], figures=False)
    assert "Latency" not in md.read_text() and "latency" not in comp


def test_conditions_are_named_by_what_differs_and_is_not_zero() -> None:
    rows = [
        _row("funnel", 0.0),
        _row("funnel", 0.005, declared=0.005),
        _row("funnel", 0.0, ball=0.53),
        _row("funnel", 0.005, declared=0.005, ball=0.53),
    ]
    noisy = [{**r, "sc.noise_rate": 0.02} for r in rows[2:]]
    for r in rows:
        r["sc.noise_rate"] = 0.0
    lat = latency_margins([*rows, *noisy])
    assert lat is not None
    assert {m["condition"] for m in lat["margins"]} == {
        "ball_mass 0",
        "ball_mass 0.53",
        "ball_mass 0.53, noise_rate 0.02",
    }
