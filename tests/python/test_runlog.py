"""The master's per-step log: rows land where the header says, and the CSV has the bytes ``np.savetxt`` wrote."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.plant.exudyn_plant import PACKED_FIELDS, PACKED_WIDTH_WITH_BALL, PlantState
from sim.run.log import PLANT_COLUMNS, RunLog, euler_columns, quaternion_to_euler
from sim.run.master import MEASURED, _inputs


def _awkward_values(rng: np.random.Generator, shape: tuple[int, int]) -> np.ndarray:
    """Every kind of value %.10g formats differently: signs, zeros, NaN/Inf, integers, tiny, huge, round-offs."""
    mags = 10.0 ** rng.integers(-20, 20, size=shape)
    data = rng.standard_normal(shape) * mags
    specials = [0.0, -0.0, np.nan, np.inf, -np.inf, 1.0, 3.0, 1e10, 9999999999.5]
    specials += [
        0.1 + 0.2,
        1e-5,
        123456789012.0,
        1e-300,
        5e-324,
        1.7976931348623157e308,
    ]
    flat = data.ravel()
    flat[: len(specials)] = specials
    flat[len(specials) :: 7] = np.round(flat[len(specials) :: 7])
    return data


def test_the_csv_has_the_bytes_of_savetxt(tmp_path: Path) -> None:
    names = [f"out{i}" for i in range(12)]
    log = RunLog(2500, names, ["case"])  # more rows than one write block
    data = _awkward_values(np.random.default_rng(7), log.data.shape)
    log.data[:] = data
    log.rows = 2345  # a diverged run: only the filled rows are written
    ours, theirs = tmp_path / "a.csv", tmp_path / "b.csv"
    log.write_csv(ours)
    np.savetxt(
        theirs,
        data[: log.rows],
        delimiter=",",
        header=",".join(log.columns),
        comments="",
        fmt="%.10g",
    )
    assert ours.read_bytes() == theirs.read_bytes()
    assert not ours.with_suffix(".csv.tmp").exists()


def test_an_empty_log_is_the_header_alone(tmp_path: Path) -> None:
    log = RunLog(10, ["a"])
    log.write_csv(tmp_path / "x.csv")
    assert (tmp_path / "x.csv").read_text() == ",".join(log.columns) + "\n"


def test_a_row_holds_the_state_then_the_outputs() -> None:
    log = RunLog(3, ["r1", "r2"], ["i1"])
    state = PlantState(
        time=0.01,
        position=np.array([1.0, 2.0, 3.0]),
        velocity=np.array([4.0, 5.0, 6.0]),
        quaternion=np.array([1.0, 0.0, 0.0, 0.0]),
        omega=np.array([7.0, 8.0, 9.0]),
        com_position=np.array([1.5, 2.5, 3.5]),
        ball_position=None,
        rope_tension=None,
        rope_stretch=None,
    )
    log.record_plant(1, state)
    assert _inputs(state).tolist() == [*range(1, 7), 1.0, 0.0, 0.0, 0.0, 7.0, 8.0, 9.0]
    # the log's plant columns hold the measurement in the order the master feeds it to the FMU
    groups = [c.split(".")[1] for c in PLANT_COLUMNS if c.startswith("plant.")]
    groups = [g for g in groups if g in MEASURED]
    assert list(dict.fromkeys(groups)) == list(MEASURED)
    log.record_fmu(1, np.array([0.5, 0.25]), np.array([3], dtype=np.int32))
    assert log.rows == 2
    row = dict(zip(log.columns, log.data[1].tolist(), strict=True))
    assert row["time"] == 0.01 and row["plant.pos.z"] == 3.0
    assert row["plant.euler.roll"] == 0.0 and row["plant.omega.x"] == 7.0
    assert np.isnan(row["plant.ball.x"]) and np.isnan(row["plant.rope.tension"])
    assert row["r2"] == 0.25 and row["i1"] == 3.0
    assert len(PLANT_COLUMNS) == log.columns.index("r1")


def _state(k: int, rng: np.random.Generator, ball: bool) -> PlantState:
    v = rng.standard_normal(19)
    return PlantState(
        time=k * 0.005,
        position=v[0:3],
        velocity=v[3:6],
        quaternion=v[6:10],
        omega=v[10:13],
        com_position=v[13:16],
        ball_position=v[16:19] if ball else None,
        rope_tension=float(k) if ball else None,
        rope_stretch=1.0 + k * 1e-6 if ball else None,
    )


def test_rows_filled_in_a_batch_equal_rows_filled_one_by_one() -> None:
    """The plant columns are filled from the kept states when the data is read: the same values as the per-step
    row of plain floats it replaced (Euler angles by quaternion_to_euler), in order or not, with or without ball."""
    rng = np.random.default_rng(3)
    for ball in (False, True):
        log = RunLog(6, ["r"])
        states = {k: _state(k, rng, ball) for k in (0, 1, 2, 4, 3)}
        for k, st in states.items():
            log.record_plant(k, st)
        assert log.rows == 5
        for k, st in states.items():
            expected = [
                st.time,
                *st.position.tolist(),
                *st.velocity.tolist(),
                *st.quaternion.tolist(),
                *quaternion_to_euler(st.quaternion),
                *st.omega.tolist(),
                *st.com_position.tolist(),
            ]
            if ball:
                assert st.ball_position is not None
                expected += [
                    *st.ball_position.tolist(),
                    st.rope_tension,
                    st.rope_stretch,
                ]
            got = log.data[k, : len(expected)].tolist()
            assert got == expected, (k, ball)
            assert np.isnan(log.data[k, len(expected) :]).all()
        assert np.isnan(log.data[5]).all()


def test_batch_euler_angles_are_bit_for_bit_the_scalar_ones() -> None:
    rng = np.random.default_rng(11)
    q = rng.standard_normal((20_000, 4))
    q[:5000, 0] += 20.0  # near level
    # gimbal lock (|sin θ| rounds past 1), zero, non-finite
    h = np.sqrt(0.5)
    q[5000:5006] = [
        [h, 0, h, 0],
        [h, 0, -h, 0],
        [0, 0, 0, 0],
        [np.nan, 0, 0, 0],
        [np.inf, 1, 0, 0],
        [-0.0, 0, 0, 0],
    ]
    roll, pitch, yaw = euler_columns(q)
    for i, row in enumerate(q):
        expected = np.array(quaternion_to_euler(row))
        got = np.array([roll[i], pitch[i], yaw[i]])
        assert got.tobytes() == expected.tobytes(), (row, got, expected)


def test_outputs_the_fmu_writes_into_its_rows() -> None:
    """The FMU writes its outputs straight into row k; Integers count once committed, and the outputs of a call
    that failed are discarded to NaN."""
    import ctypes

    rng = np.random.default_rng(5)
    log = RunLog(3, ["r1", "r2"], ["i1"])
    r1, i1 = log.columns.index("r1"), log.columns.index("i1")
    for k in range(2):
        log.record_plant(k, _state(k, rng, ball=False))
        reals = np.array([k + 0.25, k + 0.5])
        ints = np.array([k + 7], dtype=np.int32)
        ctypes.memmove(log.real_address(k), reals.ctypes.data, reals.nbytes)
        ctypes.memmove(log.integer_address(k), ints.ctypes.data, ints.nbytes)
        if k == 0:
            log.commit_fmu(0)
            assert log.fmu_reals(0).tolist() == [0.25, 0.5]
            assert log.data[0, i1] == 7.0  # read mid-run
    log.discard_fmu(1)
    data = log.data
    assert data[0, r1 : r1 + 2].tolist() == [0.25, 0.5] and data[0, i1] == 7.0
    assert np.isnan(data[1, r1:]).all()
    assert data[1, 0] == 0.005  # its plant columns are there


def test_the_plant_columns_are_the_packed_state_with_euler_angles_after_the_quaternion() -> (
    None
):
    prefix = {"time": "time", "position": "plant.pos.", "velocity": "plant.vel.",
              "quaternion": "plant.quat.", "omega": "plant.omega.", "com_position": "plant.com.",
              "ball_position": "plant.ball.", "rope_tension": "plant.rope.tension",
              "rope_stretch": "plant.rope.stretch"}  # fmt: skip
    width = {"time": 1, "quaternion": 4, "rope_tension": 1, "rope_stretch": 1}
    slots = [prefix[f] for f in PACKED_FIELDS for _ in range(width.get(f, 3))]
    columns = [c for c in PLANT_COLUMNS if not c.startswith("plant.euler.")]
    assert len(slots) == len(columns) == PACKED_WIDTH_WITH_BALL
    assert all(c.startswith(p) for c, p in zip(columns, slots, strict=True))
    assert (
        PLANT_COLUMNS.index("plant.euler.roll")
        == PLANT_COLUMNS.index("plant.quat.z") + 1
    )
