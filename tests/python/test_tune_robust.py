"""The robust tuner's parts, without a cluster: the envelope sampler (seeded, independent, disjoint), each
aggregation, the lost-horizon penalty and the constraints (NSGA-II's G, CMA-ES's penalty, the best candidate)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim.campaign import validation as val
from sim.campaign.envelope import load_envelope
from sim.campaign.objectives import (
    lost_fraction,
    parse_constraints,
    parse_objectives,
    run_value,
    score,
)
from sim.campaign.scenario import scenario_from_mapping
from sim.campaign.spec import SpecError, scenario_id
from sim.campaign.tune import _best, _Cma, _Nsga2, _tasks, load_tuning

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
GAINS = REPO / "config" / "gains"

ENVELOPE = {
    "sampler": "sobol",
    "seed": 7,
    "tuning": 8,
    "validation": 16,
    "fields": {
        "ball_mass": [0.0, 1.0],
        "rope_length": [0.1, 0.7],
        "gust_intensity": [0.0, 1.5],
        "wind_speed": [0.0, 5.0],
        "wind_heading": [0.0, 360.0],
        "noise_position": {"range": [0.0, 0.01], "resolution": 0.001},
        "delay_steps": [0, 2],
    },
}

SPEC = f"""
controller = "funnel"
gains = "{GAINS / "funnel.json"}"
optimizer = "nsga2"
objectives = [{{ metric = "rms_e", aggregate = "cvar", alpha = 0.25 }}, {{ metric = "max_e", aggregate = "worst" }}]
population = 4
[constraints]
completion = 0.75
c5 = 0.5
[[parameters]]
path = "inner.k_p_rate[2]"
[[parameters]]
path = "inner.gamma_x"
[[parameters]]
path = "funnel.q_m"
[base]
duration = 0.3
noise_rate = 0.01
[validation_base]
duration = 0.5
[envelope]
sampler = "lhs"
seed = 3
tuning = 3
validation = 5
[envelope.fields]
ball_mass = [0.2, 1.0]
wind_speed = [0.0, 5.0]
wind_heading = [0.0, 360.0]
[[validation]]
ball_mass = 0.0
"""


def _job(tmp_path: Path, text: str = SPEC) -> Any:
    p = tmp_path / "robust.toml"
    p.write_text(text)
    return load_tuning(p, FMU.read_bytes())


# -- the sampler ---------------------------------------------------------------------------------------------------


def test_envelope_is_seeded_independent_disjoint_and_in_range() -> None:
    env = load_envelope("e", ENVELOPE)
    assert env is not None
    tuning, validation = env.draw()
    assert (tuning, validation) == env.draw()  # seeded: the same sets every time
    assert len(tuning) == 8 and len(validation) == 16
    other = load_envelope("e", {**ENVELOPE, "seed": 8})
    assert other is not None and other.draw()[0] != tuning
    ids = [
        {scenario_id(scenario_from_mapping(p).identity()) for p in s}
        for s in (tuning, validation)
    ]
    assert len(ids[0]) == 8 and len(ids[1]) == 16 and not ids[0] & ids[1]
    # independent streams: the validation set is not the tuning design continued
    assert validation[:8] != tuning
    for p in tuning + validation:
        assert 0.0 <= p["ball_mass"] <= 1.0 and 0.1 <= p["rope_length"] <= 0.7
        assert math.hypot(p["wind_n"], p["wind_e"]) <= 5.0 + 1e-9
        assert p["delay_steps"] in (0, 1, 2)
        assert round(p["noise_position"] * 1000) / 1000 == p["noise_position"]
        assert "wind_speed" not in p and "wind_heading" not in p
    # space-filling: a Sobol design of 16 puts one point in each sixteenth of every axis
    masses = sorted(p["ball_mass"] for p in validation)
    assert [math.floor(16 * m) for m in masses] == list(range(16))


def test_completions_split_by_each_range_of_the_envelope() -> None:
    env = load_envelope("e", ENVELOPE)
    assert env is not None
    _, validation = env.draw()
    points = [env.coordinates(p) for p in validation]
    for p, x in zip(validation, points, strict=True):
        assert set(x) == {r.name for r in env.ranges}
        assert x["ball_mass"] == p["ball_mass"] and x["delay_steps"] == p["delay_steps"]
        # the polar wind the sampler drew, recovered from wind_n / wind_e
        speed, heading = x["wind_speed"], math.radians(x["wind_heading"])
        assert 0.0 <= x["wind_heading"] < 360.0
        assert speed * math.cos(heading) == pytest.approx(p["wind_n"], abs=1e-9)
        assert speed * math.sin(heading) == pytest.approx(p["wind_e"], abs=1e-9)
    # a hand-listed scenario that leaves a field out sits at the scenario's default
    assert env.coordinates({"ball_mass": 0.2})["gust_intensity"] == 0.0
    # the starting gains complete the light half, the tuned gains everything but the heaviest plant
    heaviest = max(p["ball_mass"] for p in validation)
    pairs = [
        {"start_status": "completed" if p["ball_mass"] <= 0.5 else "diverged",
         "tuned_status": "diverged" if p["ball_mass"] == heaviest else "completed"}
        for p in validation
    ]  # fmt: skip
    rows = val.halves({"pairs": pairs}, points, {"ball_mass": 0.5, "wind_speed": 5.0})
    assert rows[0] == {"field": "ball_mass", "split": 0.5,
                       "below": {"scenarios": 8, "start": 8, "tuned": 8},
                       "above": {"scenarios": 8, "start": 0, "tuned": 7}}  # fmt: skip
    assert rows[1]["below"] == {"scenarios": 16, "start": 8, "tuned": 15}
    assert rows[1]["above"] == {"scenarios": 0, "start": 0, "tuned": 0}
    text = "\n".join(val.halves_markdown(rows))
    assert "| ball_mass | 0.5 | 8 → 8 of 8 | 0 → 7 of 8 |" in text
    with pytest.raises(ValueError, match="one per pair"):
        val.halves({"pairs": pairs}, points[:3], {"ball_mass": 0.5})


def test_tuning_spec_draws_both_sets_and_keeps_hand_listed_ones(tmp_path: Path) -> None:
    job = _job(tmp_path)
    assert len(job.tuning) == 3
    assert len(job.validation) == 1 + 5 and job.validation[0]["ball_mass"] == 0.0
    assert all(s["duration"] == 0.3 for s in job.tuning)
    assert all(s["duration"] == 0.5 for s in job.validation)  # [validation_base]
    assert all(s["noise_rate"] == 0.01 for s in job.tuning + job.validation)
    # common random numbers: two candidates fly the same scenarios with the same seeds
    a = _tasks(job, b'{"a": 1}', job.tuning, {})
    b = _tasks(job, b'{"b": 2}', job.tuning, {})
    assert [t.scenario for t in a] == [t.scenario for t in b]
    assert len({t.scenario["seed"] for t in a}) == 3
    assert {t.gains_sha256 for t in a}.isdisjoint({t.gains_sha256 for t in b})


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"tuning": 24}, "power of 2"),
        ({"sampler": "halton"}, "sampler"),
        ({"fields": {"ball_mass": [0.0, 3.0]}}, "ball_mass"),
        ({"fields": {"wind_heading": [0.0, 90.0]}}, "needs wind_speed"),
        ({"fields": {"wind_speed": [0.0, 5.0], "wind_n": [0.0, 1.0]}}, "not both"),
        ({"fields": {"ball_massx": [0.0, 1.0]}}, "unknown scenario field"),
        (
            {"fields": {"ball_mass": {"range": [0.0, 1.0], "resolution": 2.0}}},
            "resolution",
        ),
    ],
)
def test_bad_envelope_refused(change: dict[str, Any], needle: str) -> None:
    with pytest.raises(SpecError, match=needle):
        load_envelope("e", {**ENVELOPE, **change})


def test_a_scenario_in_both_sets_is_refused(tmp_path: Path) -> None:
    # two integer values only: 4 + 4 draws must repeat a plant across the sets
    text = SPEC.replace(
        "ball_mass = [0.2, 1.0]\nwind_speed = [0.0, 5.0]\nwind_heading = [0.0, 360.0]",
        "delay_steps = [0, 1]",
    ).replace("[validation_base]\nduration = 0.5\n", "")
    with pytest.raises(SpecError, match="same plant"):
        _job(tmp_path, text)


# -- objectives ----------------------------------------------------------------------------------------------------


def test_each_aggregation() -> None:
    objs = parse_objectives(
        "o",
        [
            "rms_e",
            {"metric": "rms_e", "aggregate": "worst"},
            {"metric": "rms_e", "aggregate": "cvar", "alpha": 0.25},
            {"metric": "rms_e", "aggregate": "cvar", "alpha": 0.3},
            {"metric": "rms_e", "aggregate": "quantile", "q": 0.9},
        ],
    )
    v = [5.0, 1.0, 8.0, 2.0, 7.0, 3.0, 6.0, 4.0]
    got = {o.label: o.reduce(v) for o in objs}
    assert got == {
        "rms_e": 4.5,
        "rms_e.worst": 8.0,
        "rms_e.cvar25": 7.5,  # the worst 2 of 8
        "rms_e.cvar30": 7.0,  # ⌈0.3 × 8⌉ = 3 worst
        "rms_e.q90": pytest.approx(7.3),
    }
    for bad, needle in [
        ({"metric": "rms_e", "aggregate": "cvar"}, "alpha"),
        ({"metric": "rms_e", "aggregate": "cvar", "alpha": 1.5}, "alpha"),
        ({"metric": "rms_e", "aggregate": "mean", "q": 0.5}, "applies to"),
        ({"metric": "rms_x"}, "metric"),
        ({"metric": "rms_e", "aggregate": "median"}, "aggregate"),
    ]:
        with pytest.raises(SpecError, match=needle):
            parse_objectives("o", [bad])
    with pytest.raises(SpecError, match="twice"):
        parse_objectives("o", ["rms_e", {"metric": "rms_e"}])


def _row(
    status: str, stop: float | None = None, rms: float | None = 0.1
) -> dict[str, Any]:
    return {"status": status, "stop_time": stop, "sc.duration": 5.0, "rms_e": rms, "max_e": rms,
            "c5_violations": 0, "c5_margin_min": 0.1, "message": "refused" if status == "error" else ""}  # fmt: skip


def test_lost_horizon_penalty() -> None:
    at_takeoff, at_90 = _row("diverged", 0.05), _row("diverged", 4.5)
    assert lost_fraction(at_takeoff) == pytest.approx(0.99)
    assert lost_fraction(at_90) == pytest.approx(0.1)
    assert lost_fraction(_row("diverged", None)) == 1.0
    p = 10.0
    assert run_value(at_takeoff, "rms_e", p) == pytest.approx(19.9)
    assert run_value(at_90, "rms_e", p) == pytest.approx(11.0)
    # flying 90 % beats failing at take-off; neither beats a completed run below the penalty
    assert run_value(_row("completed"), "rms_e", p) == 0.1
    assert p <= run_value(at_90, "rms_e", p) < run_value(at_takeoff, "rms_e", p)


def test_constraints_and_refused_candidates() -> None:
    cons = parse_constraints("c", {"completion": 1.0, "c5": 0.5}, "funnel")
    assert cons.names == ["completion", "c5"]
    runs = [
        _row("completed"),
        _row("completed"),
        _row("completed"),
        _row("diverged", 1.0),
    ]
    runs[0]["c5_violations"] = 3
    s = score(parse_objectives("o", ["rms_e"]), cons, runs, 10.0, 100.0)
    assert s["constraints"] == pytest.approx(
        [0.25, 0.0]
    )  # 3 of 4 completed; 2 of 4 held C5
    assert s["violation"] == pytest.approx(0.25) and s["feasible"]
    assert s["objectives"] == [pytest.approx((0.3 + 10 * (1 + 0.8)) / 4)]
    refused = score(
        parse_objectives("o", ["rms_e"]), cons, [_row("error")], 10.0, 100.0
    )
    assert not refused["feasible"] and refused["objectives"] == [100.0]
    assert refused["constraints"] == [1.0, 1.0] and refused["message"] == "refused"
    with pytest.raises(SpecError, match="funnel"):
        parse_constraints("c", {"c5": 1.0}, "classical")
    with pytest.raises(SpecError, match="fraction"):
        parse_constraints("c", {"completion": 2.0}, "funnel")


def test_constrained_candidates_in_both_optimisers_and_the_best(tmp_path: Path) -> None:
    job = _job(tmp_path)
    cands = [
        {
            "feasible": True,
            "violation": 0.25,
            "objectives": [0.01, 0.01],
        },  # best objectives, violating
        {"feasible": True, "violation": 0.0, "objectives": [0.20, 0.30]},
        {"feasible": True, "violation": 0.0, "objectives": [0.10, 0.50]},
        {"feasible": False, "violation": 2.0, "objectives": [100.0, 100.0]},
    ]
    assert _best(job, cands) == cands[2]
    assert (
        _best(job, [cands[0], cands[3]]) == cands[0]
    )  # none meets them: the least violating
    opt = _Nsga2(job)
    assert opt.problem.n_ieq_constr == 2
    x = opt.ask()
    f = np.random.default_rng(0).random((len(x), 2))
    g = np.zeros((len(x), 2))
    g[0] = [0.5, 0.0]
    opt.tell(x, f, g)
    # pymoo got the constraints: candidate 0's violation, the others feasible
    assert opt._pop.get("CV")[:, 0].tolist() == [0.5, 0.0, 0.0, 0.0]
    assert opt.ask().shape == x.shape
    cma_job = _job(tmp_path, SPEC.replace('"nsga2"', '"cma"').replace(
        ', { metric = "max_e", aggregate = "worst" }', ""))  # fmt: skip
    es = _Cma(cma_job)
    x = es.ask()
    f = np.ones((len(x), 1))
    g = np.zeros((len(x), 2))
    g[1] = [0.25, 0.0]
    es.tell(x, f, g)
    # CMA-ES saw f + penalty × violation: the violating candidate ranked last
    worst = 1.0 + cma_job.constraints.penalty * 0.25
    assert sorted(es.es.fit.fit) == [1.0] * (len(x) - 1) + [worst]


@pytest.mark.parametrize(
    "spec", sorted(p.name for p in (REPO / "config" / "tuning").glob("*.toml"))
)
def test_every_shipped_tuning_spec_loads(spec: str) -> None:
    job = load_tuning(REPO / "config" / "tuning" / spec, FMU.read_bytes(), root=REPO)
    assert job.tuning and job.validation and job.codec.dim >= 1
