"""``python -m sim tune SPEC``: robust gain tuning of one controller over a scenario envelope, on Dask.

```toml
controller = "funnel"
gains = "config/gains/funnel.json"       # the starting gains (and everything not tuned)
optimizer = "cma"                        # "cma" (cma.CMAEvolutionStrategy, 1 objective) | "nsga2" (pymoo, ≥ 2)
objectives = [{ metric = "rms_e", aggregate = "cvar", alpha = 0.25 }]   # sim.campaign.objectives
generations = 10
population = 8
seed = 1
sigma0 = 0.3                             # cma: initial step in the (mostly log) decision space
divergence_penalty = 10.0                # a diverged run: this × (1 + fraction of the horizon lost)
infeasible_penalty = 100.0               # every objective of a candidate the FMU refuses
[constraints]                            # fractions of the tuning runs (sim.campaign.objectives)
completion = 1.0
c5 = 1.0
[[parameters]]                           # sim.campaign.gains: any numeric path, scalar / vector / spd
path = "inner.k_p_rate[2]"               # (log-Cholesky); here the yaw rate loop's P gain
range = [0.5, 2.0]
[base]                                   # scenario fields shared by both sets
duration = 5.0
[validation_base]                        # and over them, for the validation set only (e.g. the whole mission)
duration = 21.5
[envelope]                               # sim.campaign.envelope: a seeded space-filling design, drawn into
sampler = "sobol"                        # a tuning set and an independent, disjoint validation set
seed = 7
tuning = 16
validation = 64
[envelope.fields]
ball_mass = [0.0, 1.0]
[[tuning]]                               # hand-listed scenarios, added to the drawn ones (or instead of them)
ball_mass = 0.53
[[validation]]                           # scenarios it never sees: start vs tuned gains are flown on them
ball_mass = 0.8
```

**Common random numbers.** Every candidate of every generation flies the same tuning scenarios with the same
noise and gust seeds (a scenario's seed is derived from its fields), so candidates differ by their gains only.

**Infeasible candidates.** Nothing here re-implements Theorem IV.1: every candidate's gains file is given to the
FMU, and a candidate the core's validation refuses (``fmi2ExitInitializationMode`` returning Error with the core's
message, e.g. ``eta_max must be > delta1 + delta3``) is scored ``infeasible_penalty`` on every objective, violates
every constraint and is counted; its message is kept in the history.

**Resume.** After every generation the optimiser's state is pickled to ``checkpoint.pkl`` (with a hash of the spec,
the drawn scenario sets, the gains and the FMU, so a changed spec is refused rather than mixed in). Sampling is
seeded per generation, and every run is stored in ``runs.parquet`` under its configuration hash, so a tuner killed
mid-generation re-asks the same candidates and re-flies only the runs that had not finished.

**Validation** (:mod:`sim.campaign.validation`): starting and best gains on the validation set, paired by
scenario, with a Wilcoxon signed-rank test, a plain verdict and (for an envelope) the completions in each half of
every range in ``summary.md``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import pickle
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from sim.campaign import validation as val
from sim.campaign.cluster import ClusterOptions, connect
from sim.campaign.envelope import Envelope, check_disjoint, load_envelope
from sim.campaign.execute import run_tasks
from sim.campaign.gains import GainsCodec, GainsSpecError, make_entry
from sim.campaign.objectives import (
    Constraints,
    Objective,
    parse_constraints,
    parse_objectives,
    score,
)
from sim.campaign.scenario import ScenarioError, scenario_from_mapping
from sim.campaign.spec import (
    SpecError,
    check_base,
    load_document,
    make_tasks,
    sha256_bytes,
    unknown_keys,
)
from sim.campaign.store import RunStore
from sim.campaign.worker import RunTask
from sim.report.html_page import markdown_page
from sim.run.config import CONTROLLERS

log = logging.getLogger("sim.campaign.tune")

KEYS = {
    "name", "description", "controller", "gains", "optimizer", "objectives", "generations", "population", "seed",
    "sigma0", "divergence_penalty", "infeasible_penalty", "parameters", "base", "tuning", "validation", "envelope",
    "constraints", "validation_base",
}  # fmt: skip
SCORING = 2
"""Version of how runs become objectives (2: aggregates, lost-horizon penalty, constraints), in the spec hash:
a checkpoint scored otherwise is refused, not continued."""


@dataclass
class TuningJob:
    name: str
    path: Path
    document: dict[str, Any]
    controller: str
    gains_name: str
    gains_bytes: bytes
    codec: GainsCodec
    optimizer: str
    objectives: list[Objective]
    constraints: Constraints
    generations: int
    population: int
    seed: int
    sigma0: float
    divergence_penalty: float
    infeasible_penalty: float
    tuning: list[dict[str, Any]]
    validation: list[dict[str, Any]]
    fmu_sha256: str
    envelope: Envelope | None = None

    @property
    def labels(self) -> list[str]:
        return [o.label for o in self.objectives]

    @property
    def spec_hash(self) -> str:
        """Hash of what the optimisation depends on (generations excluded: raising them continues a run)."""
        doc = {
            k: v
            for k, v in self.document.items()
            if k not in ("generations", "description")
        }
        blob = json.dumps(
            {
                "doc": doc,
                "gains": sha256_bytes(self.gains_bytes),
                "fmu": self.fmu_sha256,
                # the drawn sets themselves: another scipy could draw other points from the same seed
                "tuning": self.tuning,
                "validation": self.validation,
                "scoring": SCORING,
            },
            sort_keys=True,
        )
        return hashlib.sha256(blob.encode()).hexdigest()


def _int(where: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise SpecError(f"{where} = {v!r}: allowed an integer in [{lo}, {hi}]")
    return v


def _float(where: str, v: Any, lo: float, hi: float) -> float:
    if (
        isinstance(v, bool)
        or not isinstance(v, int | float)
        or not (math.isfinite(v) and lo < v <= hi)
    ):
        raise SpecError(f"{where} = {v!r}: allowed a number in ({lo:g}, {hi:g}]")
    return float(v)


def _scenarios(
    where: str, listed: Any, drawn: Sequence[Mapping[str, Any]], base: Mapping[str, Any]
) -> list[dict[str, Any]]:
    """The hand-listed scenario tables, then the envelope's points, each over ``base`` and range-checked."""
    name = where.rsplit(".", 1)[-1]
    if listed is None and drawn:
        listed = []
    if not isinstance(listed, list) or not all(isinstance(s, dict) for s in listed):
        raise SpecError(
            f"{where} must be a non-empty array of scenario tables ([[{name}]]) or drawn from [envelope]"
        )
    if not listed and not drawn:
        raise SpecError(
            f"{where}: no scenarios; list [[{name}]] tables or give an [envelope]"
        )
    out = []
    items = [(f"{where}[{i}]", s) for i, s in enumerate(listed)]
    items += [(f"{where} (envelope point {i})", s) for i, s in enumerate(drawn)]
    for w, s in items:
        values = {**base, **s}
        try:
            scenario_from_mapping(values, w)
        except ScenarioError as exc:
            raise SpecError(str(exc)) from None
        out.append(values)
    return out


def _validation_base(where: str, value: Any, base: Mapping[str, Any]) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise SpecError(
            f"{where}.validation_base must be a table of scenario fields, got {value!r}"
        )
    try:
        scenario_from_mapping({**base, **value}, f"{where}.validation_base")
    except ScenarioError as exc:
        raise SpecError(str(exc)) from None
    return dict(value)


def load_tuning(path: Path, fmu_bytes: bytes, root: Path = Path(".")) -> TuningJob:
    doc = load_document(path)
    w = str(path)
    unknown_keys(w, doc, KEYS)
    controller = doc.get("controller", "funnel")
    if controller not in CONTROLLERS:
        raise SpecError(
            f"{w}.controller = {controller!r}: allowed {', '.join(CONTROLLERS)}"
        )
    gname = doc.get("gains")
    if not isinstance(gname, str):
        raise SpecError(
            f"{w}.gains must name the starting gains JSON, e.g. 'config/gains/funnel.json'"
        )
    gpath = Path(gname) if Path(gname).is_file() else root / gname
    if not gpath.is_file():
        raise SpecError(f"{w}.gains = {gname!r}: no such file")
    gbytes = gpath.read_bytes()
    try:
        gdoc = json.loads(gbytes)
    except ValueError as exc:
        raise SpecError(f"{w}.gains = {gname!r}: not JSON ({exc})") from None
    params = doc.get("parameters")
    if not isinstance(params, list) or not params:
        raise SpecError(
            f"{w}.parameters must be a non-empty array of tables ([[parameters]] path = …)"
        )
    try:
        codec = GainsCodec(
            gdoc,
            [make_entry(gdoc, p, f"{w}.parameters[{i}]") for i, p in enumerate(params)],
        )
    except GainsSpecError as exc:
        raise SpecError(str(exc)) from None
    optimizer = doc.get("optimizer", "cma")
    if optimizer not in ("cma", "nsga2"):
        raise SpecError(f"{w}.optimizer = {optimizer!r}: allowed 'cma' or 'nsga2'")
    objectives = parse_objectives(f"{w}.objectives", doc.get("objectives", ["rms_e"]))
    if optimizer == "cma" and len(objectives) != 1:
        raise SpecError(
            f"{w}.objectives: cma optimises exactly one objective, got "
            f"{[o.label for o in objectives]}; use nsga2"
        )
    if optimizer == "nsga2" and len(objectives) < 2:
        raise SpecError(
            f"{w}.objectives: nsga2 needs ≥ 2 objectives, got "
            f"{[o.label for o in objectives]}; use cma for one"
        )
    constraints = parse_constraints(
        f"{w}.constraints", doc.get("constraints"), controller
    )
    base = check_base(w, doc.get("base"))
    envelope = load_envelope(f"{w}.envelope", doc.get("envelope"))
    drawn_tuning, drawn_validation = envelope.draw() if envelope else ([], [])
    tuning = _scenarios(f"{w}.tuning", doc.get("tuning"), drawn_tuning, base)
    vbase = {**base, **_validation_base(w, doc.get("validation_base"), base)}
    validation = _scenarios(
        f"{w}.validation", doc.get("validation"), drawn_validation, vbase
    )
    check_disjoint(w, tuning, validation)
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise SpecError(f"{w}.name = {name!r}: allowed a non-empty string without '/'")
    return TuningJob(
        name=name,
        path=path,
        document=doc,
        controller=controller,
        gains_name=gname,
        gains_bytes=gbytes,
        codec=codec,
        optimizer=optimizer,
        objectives=objectives,
        constraints=constraints,
        generations=_int(f"{w}.generations", doc.get("generations", 10), 1, 10_000),
        population=_int(f"{w}.population", doc.get("population", 8), 2, 10_000),
        seed=_int(f"{w}.seed", doc.get("seed", 1), 0, 2**31 - 1),
        sigma0=_float(f"{w}.sigma0", doc.get("sigma0", 0.3), 0.0, 10.0),
        divergence_penalty=_float(
            f"{w}.divergence_penalty", doc.get("divergence_penalty", 10.0), 0.0, 1e12
        ),
        infeasible_penalty=_float(
            f"{w}.infeasible_penalty", doc.get("infeasible_penalty", 100.0), 0.0, 1e12
        ),
        tuning=tuning,
        validation=validation,
        fmu_sha256=sha256_bytes(fmu_bytes),
        envelope=envelope,
    )


# ------------------------------------------------------------------------------------------------------------------
# optimisers behind one ask/tell interface, seeded per generation (so a resumed tuner asks the same candidates)


def _global_randn(*shape: int) -> np.ndarray:
    """numpy's global generator, looked up at each call: cma's default ``np.random.randn`` is a bound method of
    that generator, which pickles as a *copy*, so an unpickled optimiser ignored the per-generation seed and a
    resumed tuner asked other candidates than the uninterrupted run did (test_tune.py)."""
    return np.random.randn(*shape)


class _Cma:
    def __init__(self, job: TuningJob) -> None:
        import cma

        c = job.codec
        self.penalty = job.constraints.penalty
        # no `seed` option: cma applies it only to np.random.randn itself, and every ask is seeded in tune()
        self.es = cma.CMAEvolutionStrategy(
            c.start(),
            job.sigma0,
            {"popsize": job.population, "bounds": [c.lower.tolist(), c.upper.tolist()], "randn": _global_randn,
             "verbose": -9},
        )  # fmt: skip

    def ask(self) -> np.ndarray:
        return np.asarray(self.es.ask())

    def tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        # CMA-ES has no constraints: a violated one costs `penalty` per unit (objectives module docstring)
        violation = np.clip(g, 0.0, None).sum(axis=1) if g.size else 0.0
        self.es.tell(list(x), (f[:, 0] + self.penalty * violation).tolist())


class _Nsga2:
    def __init__(self, job: TuningJob) -> None:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem

        c = job.codec
        self.problem = Problem(
            n_var=c.dim,
            n_obj=len(job.objectives),
            n_ieq_constr=len(job.constraints.names),
            xl=c.lower,
            xu=c.upper,
        )
        self.algorithm = NSGA2(pop_size=job.population)
        self.algorithm.setup(self.problem, termination=("n_gen", 10**9), seed=job.seed)
        self._pop: Any = None

    def ask(self) -> np.ndarray:
        self._pop = self.algorithm.ask()
        return np.asarray(self._pop.get("X"))

    def tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        from pymoo.core.evaluator import Evaluator
        from pymoo.problems.static import StaticProblem

        # pymoo's constraint domination: G ≤ 0 is feasible; infeasible ones rank by their total violation
        out = {"F": f, "G": g} if self.problem.n_ieq_constr else {"F": f}
        Evaluator().eval(StaticProblem(self.problem, **out), self._pop)
        self.algorithm.tell(infills=self._pop)


def _optimizer(job: TuningJob) -> _Cma | _Nsga2:
    return _Cma(job) if job.optimizer == "cma" else _Nsga2(job)


# ------------------------------------------------------------------------------------------------------------------


def score_runs(job: TuningJob, runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """A candidate's objectives and constraints from its runs over one scenario set."""
    return score(
        job.objectives,
        job.constraints,
        runs,
        job.divergence_penalty,
        job.infeasible_penalty,
    )


def _tasks(
    job: TuningJob,
    gains: bytes,
    scenarios: Sequence[Mapping[str, Any]],
    labels: Mapping[str, Any],
) -> list[RunTask]:
    return make_tasks(
        job.name,
        [job.controller],
        [(s, {**labels, "point": i}) for i, s in enumerate(scenarios)],
        {job.controller: (f"{job.name}:{sha256_bytes(gains)[:12]}", gains)},
        job.fmu_sha256,
    )


def _fly(
    client: Any,
    store: RunStore,
    job: TuningJob,
    tasks: Sequence[RunTask],
    progress: bool,
    desc: str,
) -> dict[str, dict[str, Any]]:
    """Rows by run_id: finished ones from the store, the rest flown now (each stored as it finishes)."""
    have = {
        r["run_id"]: r
        for r in store.read().to_pylist()
        if r["status"] in ("completed", "diverged")
    }
    todo = [t for t in {t.run_id: t for t in tasks}.values() if t.run_id not in have]
    out = run_tasks(
        client, todo, job_fmu(job), store.append, progress=progress, desc=desc
    )
    have.update({r["run_id"]: r for r in out.rows})
    return have


_FMU_BYTES: dict[str, bytes] = {}


def job_fmu(job: TuningJob) -> bytes:
    return _FMU_BYTES[job.fmu_sha256]


def tune(
    job: TuningJob,
    out: Path,
    opts: ClusterOptions,
    fmu_bytes: bytes | None = None,
    progress: bool = True,
    max_generations: int | None = None,
) -> dict[str, Any]:
    """Run (or resume) the tuner; ``max_generations`` stops early (tests, and a budget), keeping the checkpoint."""
    if fmu_bytes is not None:
        _FMU_BYTES[job.fmu_sha256] = fmu_bytes
    if job.fmu_sha256 not in _FMU_BYTES:
        raise ValueError(
            "tune() needs the FMU's bytes (fmu_bytes=…) the job was loaded with"
        )
    d = out / "tuning" / job.name
    store = RunStore(d)
    ckpt = d / "checkpoint.pkl"
    state: dict[str, Any]
    if ckpt.is_file():
        state = pickle.loads(ckpt.read_bytes())
        if state["spec_hash"] != job.spec_hash:
            raise SpecError(
                f"{ckpt} was written for a different spec, gains or FMU: delete it (or rename the job) to start over"
            )
        log.info("resuming %s from generation %d", job.name, state["generation"])
    else:
        state = {
            "spec_hash": job.spec_hash,
            "generation": 0,
            "optimizer": _optimizer(job),
            "candidates": [],
        }
    store.write_json("spec.json", {"file": str(job.path), "document": job.document})
    store.write_json(
        "hashes.json",
        {
            "fmu_sha256": job.fmu_sha256,
            "gains": {"file": job.gains_name, "sha256": sha256_bytes(job.gains_bytes)},
        },
    )
    store.write_json(
        "scenarios.json", {"tuning": job.tuning, "validation": job.validation}
    )
    stop = (
        job.generations
        if max_generations is None
        else min(job.generations, max_generations)
    )
    with connect(opts) as client:
        while state["generation"] < stop:
            g = state["generation"]
            np.random.seed(
                (job.seed * 100_003 + g) % 2**32
            )  # cma and pymoo draw from numpy's global generator
            opt = state["optimizer"]
            x = opt.ask()
            gains = [job.codec.to_bytes(xi) for xi in x]
            per_cand = [
                _tasks(
                    job,
                    gb,
                    job.tuning,
                    {"set": "tuning", "generation": g, "candidate": i},
                )
                for i, gb in enumerate(gains)
            ]
            rows = _fly(
                client,
                store,
                job,
                [t for ts in per_cand for t in ts],
                progress,
                f"{job.name} gen {g}",
            )
            scores = [score_runs(job, [rows[t.run_id] for t in ts]) for ts in per_cand]
            f = np.array([s["objectives"] for s in scores], dtype=float)
            gm = np.array([s["constraints"] for s in scores], dtype=float)
            opt.tell(x, f, gm.reshape(len(scores), len(job.constraints.names)))
            for i, (xi, s) in enumerate(zip(x, scores, strict=True)):
                state["candidates"].append({"generation": g, "candidate": i, "x": [float(v) for v in xi],
                                            "gains_sha256": sha256_bytes(gains[i]), **s})  # fmt: skip
            state["generation"] = g + 1
            tmp = ckpt.with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps(state))
            tmp.replace(ckpt)
            _write_history(d, job, state["candidates"])
            ok = [s for s in scores if s["feasible"] and s["violation"] <= 0]
            log.info("%s gen %d: best %s, %d refused, %d violate constraints", job.name, g,
                     min((s["objectives"][0] for s in ok), default=math.nan),
                     sum(not s["feasible"] for s in scores),
                     sum(s["feasible"] and s["violation"] > 0 for s in scores))  # fmt: skip
        cands = state["candidates"]
        best = _best(job, cands)
        best_bytes = (
            job.codec.to_bytes(best["x"]) if best is not None else job.gains_bytes
        )
        (d / "best_gains.json").write_bytes(best_bytes)
        start_tasks = _tasks(
            job, job.gains_bytes, job.validation, {"set": "validation", "candidate": -1}
        )
        best_tasks = _tasks(
            job, best_bytes, job.validation, {"set": "validation", "candidate": -2}
        )
        # the starting gains on the tuning set too, so that "best" has a reference on the scenarios it was tuned on
        start_tuning = _tasks(
            job, job.gains_bytes, job.tuning, {"set": "tuning", "candidate": -1}
        )
        vrows = _fly(
            client,
            store,
            job,
            start_tasks + best_tasks + start_tuning,
            progress,
            f"{job.name} validation",
        )
    comparison = val.compare(
        job.validation,
        [vrows[t.run_id] for t in start_tasks],
        [vrows[t.run_id] for t in best_tasks],
        job.controller,
    )
    validation: dict[str, Any] = {
        "start_on_tuning_set": score_runs(job, [vrows[t.run_id] for t in start_tuning]),
        "start": score_runs(job, [vrows[t.run_id] for t in start_tasks]),
        "tuned": score_runs(job, [vrows[t.run_id] for t in best_tasks]),
        "comparison": comparison,
    }
    if job.envelope is not None:
        # split at each range's midpoint: where in the envelope each side stopped flying
        validation["halves"] = val.halves(
            comparison,
            [job.envelope.coordinates(sc) for sc in job.validation],
            {r.name: (r.lo + r.hi) / 2 for r in job.envelope.ranges},
        )
    figs = _plots(d, job, cands) + val.write(d, comparison)
    summary = _write_summary(d, job, state, best, validation, figs)
    return {"best_gains": str(d / "best_gains.json"), "summary": str(summary), "validation": validation,
            "generations": state["generation"], "best": best, "dir": str(d)}  # fmt: skip


def _best(job: TuningJob, cands: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """Of the candidates the FMU accepted, those meeting the constraints (else the least violating ones); then
    cma: the lowest objective; nsga2: of their non-dominated ones, the lowest first objective."""
    feas = [c for c in cands if c["feasible"]]
    if not feas:
        return None
    least = min(c["violation"] for c in feas)
    pool = [c for c in feas if c["violation"] <= max(0.0, least)]
    if job.optimizer == "nsga2":
        pool = pareto(pool)
    return dict(min(pool, key=lambda c: c["objectives"][0]))


def pareto(cands: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    f = np.array([c["objectives"] for c in cands], dtype=float)
    keep = [
        not any(np.all(f[j] <= f[i]) and np.any(f[j] < f[i]) for j in range(len(f)))
        for i in range(len(f))
    ]
    return [c for c, k in zip(cands, keep, strict=True) if k]


def _write_history(d: Path, job: TuningJob, cands: Sequence[Mapping[str, Any]]) -> None:
    cols: dict[str, list[Any]] = {
        k: [c[k] for c in cands]
        for k in (
            "generation",
            "candidate",
            "feasible",
            "completed",
            "diverged",
            "violation",
            "message",
            "gains_sha256",
        )
    }
    for i, label in enumerate(job.labels):
        cols[label] = [float(c["objectives"][i]) for c in cands]
    for i, name in enumerate(job.constraints.names):
        cols[f"g.{name}"] = [float(c["constraints"][i]) for c in cands]
    cols["x"] = [list(c["x"]) for c in cands]
    pq.write_table(pa.table(cols), d / "history.parquet")


def _plots(d: Path, job: TuningJob, cands: Sequence[Mapping[str, Any]]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = []
    gens = sorted({c["generation"] for c in cands})
    fig, ax = plt.subplots(figsize=(6, 4))
    best, best_met, med, refused, violating = [], [], [], [], []
    run_best = run_best_met = math.inf
    for g in gens:
        gen = [c for c in cands if c["generation"] == g]
        fs = [c["objectives"][0] for c in gen if c["feasible"]]
        met = [c["objectives"][0] for c in gen if c["feasible"] and c["violation"] <= 0]
        run_best = min([run_best, *fs])
        run_best_met = min([run_best_met, *met])
        best.append(run_best)
        best_met.append(run_best_met)
        med.append(float(np.median(fs)) if fs else math.nan)
        refused.append(sum(not c["feasible"] for c in gen))
        violating.append(sum(c["feasible"] and c["violation"] > 0 for c in gen))
    ax.plot(gens, best, "-o", label="best so far")
    if any(math.isfinite(b) for b in best_met):
        ax.plot(gens, best_met, "-^", label="best so far meeting the constraints")
    ax.plot(gens, med, "--s", label="generation median")
    for i, g in enumerate(gens):
        note = ", ".join(
            f"{n} {t}"
            for n, t in ((refused[i], "refused"), (violating[i], "violate"))
            if n
        )
        if note:
            ax.annotate(
                note, (g, med[i] if math.isfinite(med[i]) else best[i]), fontsize=7
            )
    finite = [v for v in best + med if math.isfinite(v) and v > 0]
    # penalties next to metrics: a log axis shows both
    if finite and max(finite) > 10 * min(finite):
        ax.set_yscale("log")
    ax.set_xlabel("generation")
    ax.set_ylabel(f"{job.labels[0]} over the {len(job.tuning)} tuning scenarios")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    figs.append(d / "convergence.png")
    fig.savefig(figs[-1], dpi=110)
    plt.close(fig)
    if len(job.objectives) >= 2:
        feas = [c for c in cands if c["feasible"]]
        met = [c for c in feas if c["violation"] <= 0]
        front = pareto(met) if met else []
        fig, ax = plt.subplots(figsize=(6, 4))
        for group, color, label, size in (
            (
                [c for c in feas if c["violation"] > 0],
                "0.8",
                "constraints violated",
                10,
            ),
            (met, "0.45", "constraints met", 12),
            (front, "tab:blue", "Pareto front", 25),
        ):
            ax.scatter(
                [c["objectives"][0] for c in group],
                [c["objectives"][1] for c in group],
                s=size,
                c=color,
                label=label,
            )
        ax.set_xlabel(job.labels[0])
        ax.set_ylabel(job.labels[1])
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        figs.append(d / "pareto.png")
        fig.savefig(figs[-1], dpi=110)
        plt.close(fig)
        pq.write_table(
            pa.table(
                {
                    "x": [list(c["x"]) for c in front],
                    **{
                        label: [c["objectives"][i] for c in front]
                        for i, label in enumerate(job.labels)
                    },
                }
            ),
            d / "pareto_front.parquet",
        )
    return figs


def _objectives_text(job: TuningJob, score: Mapping[str, Any]) -> str:
    text = ", ".join(
        f"{label} = {v:.4g}"
        for label, v in zip(job.labels, score["objectives"], strict=True)
    )
    return f"{text} ({score['completed']} completed, {score['diverged']} diverged)"


def _write_summary(d: Path, job: TuningJob, state: Mapping[str, Any], best: Mapping[str, Any] | None,
                   validation: Mapping[str, Any], figs: Sequence[Path]) -> Path:  # fmt: skip
    cands = state["candidates"]
    refused = [c for c in cands if not c["feasible"]]
    violating = [c for c in cands if c["feasible"] and c["violation"] > 0]
    sets = (
        f"{len(job.tuning)} tuning scenarios"
        if job.envelope is None
        else f"{len(job.tuning)} tuning scenarios ({job.envelope.sampler} design, seed {job.envelope.seed}; "
        f"validation on {len(job.validation)} others)"
    )
    lines = [f"# Tuning `{job.name}` ({job.optimizer}, {job.controller})", ""]
    lines.append(f"{state['generation']} generations × {job.population} candidates over {sets}; "
                 f"{len(refused)} of {len(cands)} candidates refused by the FMU (infeasible), "
                 f"{len(violating)} violated a constraint "
                 f"({', '.join(job.constraints.names) or 'none set'}).")  # fmt: skip
    if refused:
        msg = refused[0]["message"]
        lines.append(f"First refusal: `{msg.splitlines()[0] if msg else ''}`")
    lines.append("")
    if best is not None:
        met = (
            ""
            if best["violation"] <= 0
            else " — no candidate met the constraints; the least violating"
        )
        lines.append(f"Best (generation {best['generation']}, candidate {best['candidate']}){met}: "
                     + _objectives_text(job, best) + ".")  # fmt: skip
    else:
        lines.append("No feasible candidate: best_gains.json = the starting gains.")
    lines.append(
        "Starting gains on the same tuning set: "
        + _objectives_text(job, validation["start_on_tuning_set"])
        + "."
    )
    lines += ["", "## Validation (scenarios the tuner never saw)", ""]
    comp = validation["comparison"]
    lines += val.markdown(comp)
    if "halves" in validation:
        lines += [
            "",
            "Completed in each half of the envelope's ranges (split at the midpoint):",
            "",
        ]
        lines += val.halves_markdown(validation["halves"])
    flips = [
        p for p in comp["pairs"] if (p["start_status"] == "completed") != (p["tuned_status"] == "completed")
    ]  # fmt: skip
    if flips:
        # the fields the validation set varies (the base's are the same in every row)
        varied = [k for k in comp["pairs"][0]["scenario"]
                  if len({repr(p["scenario"].get(k)) for p in comp["pairs"]}) > 1]  # fmt: skip
        lines += ["", "Scenarios only one of them completed:", "",
                  "| scenario | starting gains | tuned gains |", "|---|---|---|"]  # fmt: skip
        for p in flips:
            sc = ", ".join(
                f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}"
                for k, v in p["scenario"].items()
                if k in varied
            )
            lines.append(
                " | ".join(
                    [f"| {sc}"]
                    + [
                        f"{p[f'{side}_status']} at {p[f'{side}_stop_time']:.3g} s"
                        if p[f"{side}_status"] != "completed"
                        else f"completed, RMS {p[f'{side}_rms_e']:.4g}"
                        for side in val.SIDES
                    ]
                )
                + " |"
            )
    lines += ["", "Every pair: `validation.parquet`."]
    if figs:
        lines += [""] + [f"![{p.stem}]({p.name})" for p in figs]
    md = d / "summary.md"
    md.write_text("\n".join(lines) + "\n")
    markdown_page(md)  # report.html: the same, self-contained (figures embedded)
    (d / "summary.json").write_text(json.dumps({"validation": validation, "best": best, "infeasible": len(refused),
                                                "violating": len(violating), "candidates": len(cands)},
                                               indent=2, default=str) + "\n")  # fmt: skip
    return md
