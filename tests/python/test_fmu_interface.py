"""The modelDescription carries exactly the interface of issue 3: names, types, causality, variability, units."""

from __future__ import annotations

import json

from fmu_harness import (
    CMD_ACCELERATION,
    CMD_POSITION,
    CMD_VELOCITY,
    CMD_YAW,
    FUNNEL_SCALARS,
    MEASUREMENT,
    MOTOR_COMMAND,
    MOTOR_REQUESTED,
    MOTOR_THRUST,
    OMEGA,
    POSITION,
    REF_POSITION,
    REF_VELOCITY,
    REPO_ROOT,
    USER_POSITION,
    USER_VELOCITY,
    USER_YAW,
    VELOCITY,
    FmuInfo,
)

REAL_OUTPUTS = (
    MOTOR_THRUST
    + MOTOR_REQUESTED
    + MOTOR_COMMAND
    + ("u.thrust", "u.moment.x", "u.moment.y", "u.moment.z")
    + REF_POSITION
    + REF_VELOCITY
    + USER_POSITION
    + USER_VELOCITY
    + (USER_YAW, "error.norm", "error.user_norm")
    + (
        "funnel.weighted_error",
        "funnel.diameter",
        "funnel.eta",
        "funnel.H",
        "funnel.xi",
        "funnel.lambda_sat",
    )
    + ("adapt.norm.Kx", "adapt.norm.Kr", "adapt.norm.Theta")
)
REAL_INPUTS = MEASUREMENT + CMD_POSITION + CMD_VELOCITY + CMD_ACCELERATION + (CMD_YAW,)


def _problems(info: FmuInfo, names: tuple[str, ...], **expected: str) -> list[str]:
    problems = []
    for name in names:
        if name not in info.variables:
            problems.append(f"{name}: missing")
            continue
        v = info.var(name)
        for attr, want in expected.items():
            got = getattr(v, attr)
            if got != want:
                problems.append(f"{name}: {attr}={got!r}, expected {want!r}")
    return problems


def test_inputs_are_continuous_reals_with_start_values(fmu_info: FmuInfo) -> None:
    problems = _problems(
        fmu_info, REAL_INPUTS, type="Real", causality="input", variability="continuous"
    )
    problems += [
        f"{n}: no start value"
        for n in REAL_INPUTS
        if n in fmu_info.variables and fmu_info.var(n).start is None
    ]
    assert not problems, "\n".join(problems)
    declared = {str(v.name) for v in fmu_info.by(causality="input")}
    assert declared == set(REAL_INPUTS), (
        f"unexpected inputs: {sorted(declared - set(REAL_INPUTS))}"
    )


def test_outputs_are_the_issue_list(fmu_info: FmuInfo) -> None:
    problems = _problems(fmu_info, REAL_OUTPUTS, type="Real", causality="output")
    problems += _problems(
        fmu_info, ("funnel.case",), type="Integer", causality="output"
    )
    assert not problems, "\n".join(problems)
    declared = {str(v.name) for v in fmu_info.by(causality="output")}
    expected = set(REAL_OUTPUTS) | {"funnel.case"}
    assert declared == expected, f"unexpected outputs: {sorted(declared - expected)}"


def test_parameters_are_fixed_with_the_shipped_defaults(fmu_info: FmuInfo) -> None:
    problems = _problems(
        fmu_info, ("controller", "reference"), type="Enumeration", causality="parameter"
    )
    problems += _problems(
        fmu_info, ("gains_file", "mission_file"), type="String", causality="parameter"
    )
    problems += _problems(
        fmu_info, (*FUNNEL_SCALARS, "vehicle.mass"), type="Real", causality="parameter"
    )
    problems += _problems(
        fmu_info,
        (
            "controller",
            "reference",
            "gains_file",
            "mission_file",
            *FUNNEL_SCALARS,
            "vehicle.mass",
        ),
        variability="fixed",
    )
    assert not problems, "\n".join(problems)
    assert set(fmu_info.enumeration_items("controller")) == {
        "funnel",
        "classical",
        "baseline",
    }
    assert set(fmu_info.enumeration_items("reference")) == {"mission", "external"}
    controller = fmu_info.enumeration_items("controller")
    assert int(fmu_info.var("controller").start) == controller["funnel"], (
        "the default controller is funnel"
    )
    assert (
        int(fmu_info.var("reference").start)
        == fmu_info.enumeration_items("reference")["mission"]
    )

    # The parameter start values are the numbers of the shipped gains file, so the XML documents the defaults.
    gains = json.loads(
        (REPO_ROOT / "config" / "gains" / "funnel.json").read_text(encoding="utf-8")
    )
    wrong = []
    for name in FUNNEL_SCALARS:
        want = float(gains["funnel"][name.removeprefix("funnel.")])
        got = float(fmu_info.var(name).start)
        if got != want:
            wrong.append(f"{name}: start {got}, gains file {want}")
    if float(fmu_info.var("vehicle.mass").start) != float(gains["vehicle"]["mass"]):
        wrong.append(
            f"vehicle.mass: start {fmu_info.var('vehicle.mass').start}, gains {gains['vehicle']['mass']}"
        )
    assert not wrong, "\n".join(wrong)


def test_every_variable_is_described_and_units_are_declared(fmu_info: FmuInfo) -> None:
    undescribed = [
        str(v.name)
        for v in fmu_info.md.modelVariables
        if not (v.description or "").strip()
    ]
    assert not undescribed, f"variables without a description: {undescribed}"
    declared_units = {str(u.name) for u in fmu_info.md.unitDefinitions}
    used = {str(v.unit) for v in fmu_info.md.modelVariables if v.unit}
    assert used <= declared_units, (
        f"units used but not in UnitDefinitions: {sorted(used - declared_units)}"
    )
    # Units are compared by their SI base-unit exponents (kg, m, s, rad), not by spelling.
    si = {
        "m": (0, 1, 0, 0),
        "m/s": (0, 1, -1, 0),
        "rad/s": (0, 0, -1, 1),
        "N": (1, 1, -2, 0),
        "N.m": (1, 2, -2, 0),
        "rad": (0, 0, 0, 1),
        "kg": (1, 0, 0, 0),
    }
    expected = {
        **{n: "m" for n in POSITION + CMD_POSITION + REF_POSITION + USER_POSITION},
        **{n: "m/s" for n in VELOCITY + CMD_VELOCITY + REF_VELOCITY + USER_VELOCITY},
        **{n: "rad/s" for n in OMEGA},
        **{n: "N" for n in MOTOR_THRUST + MOTOR_REQUESTED + ("u.thrust",)},
        **{n: "N.m" for n in ("u.moment.x", "u.moment.y", "u.moment.z")},
        **{n: "rad" for n in (CMD_YAW, USER_YAW)},
        "vehicle.mass": "kg",
    }
    units = {str(u.name): u for u in fmu_info.md.unitDefinitions}
    wrong = []
    for name, want in expected.items():
        unit = units.get(str(fmu_info.var(name).unit))
        base = unit.baseUnit if unit is not None else None
        got = None if base is None else (base.kg, base.m, base.s, base.rad)
        if got != si[want] or (
            base is not None and (base.factor, base.offset) != (1.0, 0.0)
        ):
            wrong.append(
                f"{name}: unit {fmu_info.var(name).unit!r} (base {got}), expected {want} {si[want]}"
            )
    assert not wrong, "\n".join(wrong)
    assert fmu_info.md.variableNamingConvention == "structured"
