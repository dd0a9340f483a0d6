"""Every numeric path of a gains file is a tuning parameter (the inner and yaw loop included), decoded where it
belongs; what is not a gain is refused by name; an inner-loop candidate the FMU refuses is an error row with the
FMU's own message (which the tuner scores infeasible)."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim.campaign.gains import GainsCodec, GainsSpecError, make_entry, numeric_paths
from sim.campaign.worker import RunTask, fly

REPO = Path(__file__).resolve().parents[2]
FMU = REPO / "build" / "FunnelMRAC.fmu"
GAINS = REPO / "config" / "gains"


@pytest.mark.parametrize("name", ["funnel.json", "classical.json"])
def test_every_numeric_path_is_tunable(name: str) -> None:
    doc = json.loads((GAINS / name).read_text())
    paths = numeric_paths(doc)
    kinds = dict(paths)
    assert kinds["inner.k_p_rate"] == "vector" and kinds["outer.q"] == "spd"
    assert "safety.enabled" not in kinds and "yaw_reference" not in kinds
    entries = []
    for path, _kind in paths:
        spec: dict[str, Any] = {"path": path}
        try:
            entries.append(make_entry(doc, spec, "t"))
        except (
            GainsSpecError
        ) as exc:  # an entry that starts at 0 is tuned on a linear scale
            assert "starts at 0" in str(exc)
            entries.append(
                make_entry(doc, {**spec, "scale": "linear", "range": [-1, 1]}, "t")
            )
    codec = GainsCodec(doc, entries)
    again = codec.decode(codec.start())
    assert _close(again, doc)


def _close(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float | int) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15)
    return bool(a == b)


def test_inner_and_yaw_loop_parameters_decode_where_they_belong() -> None:
    doc = json.loads((GAINS / "funnel.json").read_text())
    entries = [
        make_entry(doc, {"path": "inner.k_p_rate[2]", "range": [0.5, 2.0]}, "t"),
        make_entry(doc, {"path": "inner.gamma_theta"}, "t"),
        make_entry(doc, {"path": "inner.projection.semi_axis_kx"}, "t"),
        make_entry(doc, {"path": "outer.q", "offdiag": 0.1}, "t"),
    ]
    assert [e.kind for e in entries] == ["scalar", "vector", "scalar", "spd"]
    codec = GainsCodec(doc, entries)
    assert codec.dim == 1 + 6 + 1 + 21
    x = codec.start()
    x[0] = math.log(2.0)
    x[1:7] = math.log(0.5)
    x[7] = math.log(1.5)
    out = codec.decode(x)
    assert out["inner"]["k_p_rate"] == [
        45,
        45,
        pytest.approx(45.0),
    ]  # only the yaw (z) component
    assert out["inner"]["gamma_theta"] == pytest.approx([1000.0] * 6)
    assert out["inner"]["projection"]["semi_axis_kx"] == pytest.approx(7.5)
    assert _close(out["outer"], doc["outer"])  # q at its starting point
    for spec, needle in [
        ({"path": "safety.enabled"}, "switch"),
        ({"path": "funnel.lambda_sat_form"}, "name"),
        ({"path": "inner.dead_zone"}, "inner.dead_zone.e0"),
        ({"path": "inner.k_p_rate[3]"}, r"index \[3\]: a list of 3"),
        ({"path": "inner.k_p_rat"}, "did you mean inner.k_p_rate"),
    ]:
        with pytest.raises(GainsSpecError, match=needle):
            make_entry(doc, spec, "t")
    with pytest.raises(GainsSpecError, match="overlap"):
        GainsCodec(
            doc,
            [
                make_entry(doc, {"path": p}, "t")
                for p in ("inner.k_p_rate", "inner.k_p_rate[2]")
            ],
        )


def test_an_inner_loop_candidate_the_fmu_refuses_is_infeasible_with_its_message(
    tmp_path: Path,
) -> None:
    fmu = FMU.read_bytes()
    doc = json.loads((GAINS / "funnel.json").read_text())
    codec = GainsCodec(
        doc, [make_entry(doc, {"path": "inner.dead_zone.e0", "range": [0.5, 4.0]}, "t")]
    )
    ok, bad = (
        codec.to_bytes([math.log(k)]) for k in (1.5, 3.0)
    )  # e0 = 0.0015 < e1 = 0.002; 0.003 > e1
    rows = [
        fly(RunTask(f"r{i}", "t", "funnel", {"duration": 0.05}, hashlib.sha256(fmu).hexdigest(), f"g{i}", g,
                    hashlib.sha256(g).hexdigest()), fmu)
        for i, g in enumerate((ok, bad))
    ]  # fmt: skip
    assert rows[0]["status"] == "completed", rows[0]["message"]
    assert rows[1]["status"] == "error" and rows[1]["cause"] == "fmu_refused"
    assert "inner.dead_zone" in rows[1]["message"]


def test_a_uniform_entry_scales_a_whole_vector_or_matrix_by_one_multiplier() -> None:
    doc = json.loads((GAINS / "funnel.json").read_text())
    codec = GainsCodec(
        doc,
        [
            make_entry(doc, {"path": "inner.k_p_rate", "uniform": True}, "t"),
            make_entry(
                doc, {"path": "funnel.q_m", "uniform": True, "range": [0.25, 2.0]}, "t"
            ),
        ],
    )
    assert codec.dim == 2
    out = codec.decode([math.log(0.5), math.log(1.5)])
    assert out["inner"]["k_p_rate"] == pytest.approx([22.5, 22.5, 11.25])
    q = np.array(out["funnel"]["q_m"])
    np.testing.assert_allclose(q, 1.5 * np.array(doc["funnel"]["q_m"]), rtol=1e-15)
    assert _close(codec.decode(codec.start()), doc)
    cases: list[tuple[Mapping[str, Any], str]] = [
        ({"path": "funnel.eta_max", "uniform": True}, "uniform"),
        ({"path": "inner.k_p_rate", "uniform": True, "scale": "linear"}, "uniform"),
        ({"path": "funnel.q_m", "uniform": True, "offdiag": 0.1}, "offdiag"),
        ({"path": "inner.k_p_rate", "uniform": "yes"}, "uniform"),
    ]
    for spec, needle in cases:
        with pytest.raises(GainsSpecError, match=needle):
            make_entry(doc, spec, "t")


@pytest.mark.parametrize("name", sorted(p.name for p in GAINS.glob("*-envelope.json")))
def test_shipped_envelope_gains_fly(name: str) -> None:
    """The tuned gains shipped beside the paper's (issue 23's envelope tuning) load in the FMU and fly."""
    fmu = FMU.read_bytes()
    gains = (GAINS / name).read_bytes()
    controller = json.loads(gains)["controller"]
    assert name == f"{controller}-envelope.json"
    row = fly(
        RunTask(name, "t", controller, {"duration": 0.1}, hashlib.sha256(fmu).hexdigest(), name, gains,
                hashlib.sha256(gains).hexdigest()),
        fmu,
    )  # fmt: skip
    assert row["status"] == "completed", row["message"]
