"""The quick tuner: infeasible candidates counted, stopped after one generation and resumed from its checkpoint
(generation 0 not flown again), and a best-gains file the FMU accepts. Also the log-Cholesky encoding."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

from sim.campaign.cluster import ClusterOptions, local_cluster
from sim.campaign.gains import GainsCodec, make_entry
from sim.campaign.spec import SpecError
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
    opt.tell(x, np.random.default_rng(0).random((len(x), len(job.objectives))))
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
        codec.decode(codec.start())["funnel"]["q_m"], doc["funnel"]["q_m"], atol=1e-12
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

    from sim.campaign.tune import _Nsga2, pareto, score

    text = (REPO / "config" / "tuning" / "funnel-robust.toml").read_text()
    job = load_tuning_text(text)
    opt = _Nsga2(job)
    x = opt.ask()
    assert x.shape == (job.population, job.codec.dim)
    assert np.all(x >= job.codec.lower) and np.all(x <= job.codec.upper)
    f = np.random.default_rng(1).random((job.population, 2))
    opt.tell(x, f)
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
    s = score(job, [refused])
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
