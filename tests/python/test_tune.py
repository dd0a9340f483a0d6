"""The quick tuner: infeasible candidates counted, stopped after one generation and resumed from its checkpoint
(generation 0 not flown again), and a best-gains file the FMU accepts. An envelope tuner interrupted in the middle
of a generation asks the same candidates again and writes the paired validation. Also the log-Cholesky encoding."""

from __future__ import annotations

import hashlib
import json
import pickle
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

from sim.campaign.cluster import ClusterOptions, local_cluster
from sim.campaign.execute import Interrupted
from sim.campaign.gains import GainsCodec, make_entry
from sim.campaign.spec import SpecError
from sim.campaign.store import RunStore, read_runs
from sim.campaign.tune import load_tuning, tune
from sim.campaign.worker import RunTask, fly

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    c = local_cluster(2)
    try:
        yield c
    finally:
        c.close()


def _quick(tmp: Path) -> Path:
    text = (REPO / "config" / "tuning" / "quick.toml").read_text()
    text = text.replace(
        '"config/gains/funnel.json"', f'"{REPO / "config" / "gains" / "funnel.json"}"'
    )
    p = tmp / "quick.toml"
    p.write_text(text.replace("duration = 0.5", "duration = 0.3"))
    return p


def test_quick_tuner_resumes_and_writes_gains_the_fmu_accepts(
    cluster: Any, tmp_path: Path
) -> None:
    fmu = FMU.read_bytes()
    job = load_tuning(_quick(tmp_path), fmu)
    opts = ClusterOptions(scheduler=cluster.scheduler_address)
    first = tune(job, tmp_path / "out", opts, fmu, progress=False, max_generations=1)
    assert first["generations"] == 1
    d = Path(first["dir"])
    parts_after_1 = {p.name for p in (d / "runs.parquet").glob("part-*")}
    second = tune(job, tmp_path / "out", opts, fmu, progress=False)
    assert second["generations"] == 2
    parts_after_2 = {p.name for p in (d / "runs.parquet").glob("part-*")}
    assert parts_after_1 <= parts_after_2
    hist = pq.read_table(d / "history.parquet").to_pylist()
    assert [h["generation"] for h in hist] == [0] * 4 + [1] * 4
    # generation 1 flew 4 candidates × 2 scenarios (+ validation); generation 0 was not flown again
    new_tuning = [p for p in parts_after_2 - parts_after_1]
    assert len(new_tuning) <= 4 * 2 + 2
    for h in hist:
        if not h["feasible"]:
            assert "eta_max" in h["message"] and h["rms_e"] == job.infeasible_penalty
    for f in ("best_gains.json", "convergence.png", "checkpoint.pkl", "summary.md"):
        assert (d / f).is_file(), f
    assert "Validation" in (d / "summary.md").read_text()
    # report.html: the summary as one page, the convergence and validation plots inside it and its validation table
    page = (d / "report.html").read_text()
    assert page.count('src="data:image/png;base64,') == 2 and "<h2>Validation" in page
    assert 'alt="convergence"' in page and 'alt="validation_rms"' in page
    # the validation table, and the scenarios only one side completed when there are such
    flips = second["validation"]["comparison"]["completion_pairs"]
    one_sided = flips["only_start_completed"] + flips["only_tuned_completed"]
    assert page.count("<table>") == 1 + (one_sided > 0)
    best = (d / "best_gains.json").read_bytes()
    row = fly(
        RunTask("best", "t", "funnel", {"duration": 0.2}, hashlib.sha256(fmu).hexdigest(), "best",
                best, hashlib.sha256(best).hexdigest()),
        fmu,
    )  # fmt: skip
    assert row["status"] == "completed", row["message"]
    # a changed spec is not mixed into the old checkpoint
    changed = _quick(tmp_path)
    changed.write_text(changed.read_text().replace("seed = 3", "seed = 4"))
    with pytest.raises(SpecError, match="different spec"):
        tune(load_tuning(changed, fmu), tmp_path / "out", opts, fmu, progress=False)


ENVELOPE = f"""
controller = "funnel"
gains = "{REPO / "config" / "gains" / "funnel.json"}"
optimizer = "cma"
objectives = [{{ metric = "rms_e", aggregate = "cvar", alpha = 0.5 }}]
generations = 2
population = 4
seed = 5
[constraints]
completion = 1.0
[[parameters]]
path = "inner.k_p_rate[2]"
[[parameters]]
path = "outer.k_p"
[base]
duration = 0.2
[envelope]
seed = 2
tuning = 2
validation = 4
[envelope.fields]
ball_mass = [0.3, 0.9]
noise_position = [0.0, 0.005]
"""


def test_envelope_tuner_interrupted_mid_generation_asks_the_same_candidates(
    cluster: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fmu = FMU.read_bytes()
    spec = tmp_path / "envelope.toml"
    spec.write_text(ENVELOPE)
    opts = ClusterOptions(scheduler=cluster.scheduler_address)
    # Ctrl-C after 3 of generation 1's 8 runs are on disk (SIGKILL leaves the same: generation 0's checkpoint)
    stored: list[dict[str, Any]] = []
    append = RunStore.append

    def append_then_interrupt(self: RunStore, row: dict[str, Any]) -> Path:
        out = append(self, row)
        if row.get("generation") == 1:
            stored.append(row)
            if len(stored) == 3:
                raise KeyboardInterrupt
        return out

    monkeypatch.setattr(RunStore, "append", append_then_interrupt)
    with pytest.raises(Interrupted):
        tune(load_tuning(spec, fmu), tmp_path / "out", opts, fmu, progress=False)
    monkeypatch.undo()
    d = tmp_path / "out" / "tuning" / "envelope"
    assert pickle.loads((d / "checkpoint.pkl").read_bytes())["generation"] == 1
    res = tune(load_tuning(spec, fmu), tmp_path / "out", opts, fmu, progress=False)
    assert res["generations"] == 2
    hist = pq.read_table(d / "history.parquet").to_pylist()
    asked = {h["gains_sha256"] for h in hist if h["generation"] == 1}
    assert len(asked) == 4 and {r["gains_sha256"] for r in stored} <= asked
    # nothing stored before the interrupt was flown again
    per_run = Counter(p.name.split("-")[1] for p in (d / "runs.parquet").glob("part-*"))
    assert all(per_run[r["run_id"]] == 1 for r in stored)
    assert set(hist[0]) >= {"rms_e.cvar50", "g.completion", "violation", "completed"}
    runs = read_runs(d / "runs.parquet").to_pylist()
    assert len({r["run_id"] for r in runs if r["generation"] == 1}) == 4 * 2
    comp = res["validation"]["comparison"]
    assert comp["scenarios"] == 4 and len(comp["pairs"]) == 4
    assert comp["verdict"] in ("better", "worse", "mixed", "not distinguishable")
    assert comp["start"]["completed"] + comp["tuned"]["completed"] >= 1
    assert pq.read_table(d / "validation.parquet").num_rows == 4
    assert (d / "validation_rms.png").is_file()
    text = (d / "summary.md").read_text()
    assert f"Verdict: {comp['verdict']}." in text and "Wilcoxon" in text
    assert "sobol design, seed 2" in text
    # where in the envelope each side completed: both ranges, split at their midpoints, every pair counted once
    halves = res["validation"]["halves"]
    assert [(h["field"], h["split"]) for h in halves] == [
        ("ball_mass", 0.6),
        ("noise_position", 0.0025),
    ]
    for h in halves:
        assert h["below"]["scenarios"] + h["above"]["scenarios"] == 4
        for side in ("start", "tuned"):
            assert h["below"][side] + h["above"][side] == comp[side]["completed"]
    assert "| ball_mass | 0.6 |" in text


@pytest.mark.parametrize("spec", ["quick.toml", "funnel-robust.toml"])
def test_an_unpickled_optimiser_asks_what_the_running_one_asks(spec: str) -> None:
    """What a tuner resumed from its checkpoint relies on: after the same seeding, the optimiser restored from
    the pickle asks the same next generation as the one that never stopped."""
    import pickle

    from sim.campaign.tune import _optimizer

    job = load_tuning_text((REPO / "config" / "tuning" / spec).read_text())
    opt = _optimizer(job)
    np.random.seed(1)
    x = opt.ask()
    f = np.random.default_rng(0).random((len(x), len(job.objectives)))
    opt.tell(x, f, np.zeros((len(x), len(job.constraints.names))))
    restored = pickle.loads(pickle.dumps(opt))
    np.random.seed(2)
    running = opt.ask()
    np.random.seed(2)
    np.testing.assert_array_equal(restored.ask(), running)


def test_log_cholesky_covers_only_spd_matrices() -> None:
    doc = json.loads((REPO / "config" / "gains" / "funnel.json").read_text())
    e = make_entry(
        doc,
        {"path": "funnel.q_m", "kind": "spd", "range": [0.2, 5.0], "offdiag": 1.0},
        "t",
    )
    codec = GainsCodec(doc, [e])
    assert codec.dim == 21
    np.testing.assert_allclose(
        codec.decode(codec.start())["funnel"]["q_m"],
        doc["funnel"]["q_m"],
        atol=1e-12,
    )
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = codec.lower + rng.random(codec.dim) * (codec.upper - codec.lower)
        m = np.array(codec.decode(x)["funnel"]["q_m"])
        assert np.array_equal(m, m.T) and np.linalg.eigvalsh(m)[0] > 0


@pytest.mark.parametrize(
    ("old", "new", "needle"),
    [
        ('optimizer = "cma"', 'optimizer = "ga"', "optimizer"),
        ('path = "funnel.eta_max"', 'path = "funnel.eta_maxx"', "eta_maxx"),
        ('objectives = ["rms_e"]', 'objectives = ["rms_e", "max_e"]', "exactly one"),
        ("ball_mass = 0.9", "ball_mass = 9.0", "ball_mass"),
    ],
)
def test_bad_tuning_spec_refused(
    tmp_path: Path, old: str, new: str, needle: str
) -> None:
    p = _quick(tmp_path)
    p.write_text(p.read_text().replace(old, new, 1))
    with pytest.raises(SpecError, match=needle):
        load_tuning(p, FMU.read_bytes())


def test_nsga2_ask_tell_survives_a_checkpoint_round_trip() -> None:
    import pickle

    from sim.campaign.tune import _Nsga2, pareto, score_runs

    text = (REPO / "config" / "tuning" / "funnel-robust.toml").read_text()
    job = load_tuning_text(text)
    opt = _Nsga2(job)
    x = opt.ask()
    assert x.shape == (job.population, job.codec.dim)
    assert np.all(x >= job.codec.lower) and np.all(x <= job.codec.upper)
    f = np.random.default_rng(1).random((job.population, 2))
    opt.tell(x, f, np.zeros((job.population, 0)))
    again = pickle.loads(pickle.dumps(opt))
    assert again.ask().shape == x.shape
    front = pareto([{"objectives": list(fi)} for fi in f])
    assert 1 <= len(front) <= job.population
    refused = {
        "status": "error",
        "message": "eta_max must be > delta1 + delta3",
        "rms_e": None,
        "max_e": None,
    }
    s = score_runs(job, [refused])
    assert not s["feasible"] and s["objectives"] == [job.infeasible_penalty] * 2


def load_tuning_text(text: str) -> Any:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "job.toml"
        p.write_text(
            text.replace(
                '"config/gains/funnel.json"',
                f'"{REPO / "config" / "gains" / "funnel.json"}"',
            )
        )
        return load_tuning(p, FMU.read_bytes())
