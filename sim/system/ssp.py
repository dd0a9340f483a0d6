"""The closed loop as an SSP 1.0 package: ``build/FunnelMRAC-X8.ssp`` (``make ssp``), written with pyssp-standard;
``--airframe quad``: build/FunnelMRAC-quad.ssp from that airframe's two FMUs (its motor count in the connections).

Contents: both FMUs in resources/, and two SSDs per paper run (condition × controller). ``SystemStructure.ssd`` is
the default run (nominal, funnel); ``<condition>-<controller>.ssd`` are the run variants (an SSP archive may hold
further SSDs besides SystemStructure.ssd as variants of the system), for a Gauss-Seidel engine (fmpy-gs: the
master's exchange order); ``<condition>-<controller>-jacobi.ssd`` are the same runs for a Jacobi engine (libcosim,
fmpy.ssp), whose exchange holds the thrusts one communication step late: they declare that step to the controller
as its ``latency`` parameter, so that it predicts the state over it (issue 22; an FMU built without the parameter
gets none, with a warning, and then flies them as the plain variants). Every SSD has the same components and
connections; only the inline ParameterBindings of the two components differ.

Why variants and not one SSD with several ParameterSets: neither engine lets the user pick a parameter set.
fmpy 0.3.x ``simulate_ssp`` reads only SystemStructure.ssd and applies only the ParameterSet it is handed;
libcosimpy 0.0.6's ``from_ssp_file`` has no parameter-set argument. A run is therefore selected by promoting its
variant to SystemStructure.ssd (:func:`run_ssp`), which both engines then read unchanged.

The controller is selected twice, because each engine can set only one of the two ways: ``controller`` (an FMI
Enumeration, written as ssv:Integer 1/2: fmpy sets it with fmi2SetInteger; libcosim 0.0.6 ignores Enumeration
variables) and ``gains_file`` = ``gains/<controller>.json`` (a String: libcosim sets it, fmpy.ssp cannot set
Strings; the FMU's gains file names the controller, and the FMU resolves the path in its resources/).
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import xmlschema
from pyssp_standard.common_content_ssc import TypeInteger, TypeReal
from pyssp_standard.parameter_types import ParameterType
from pyssp_standard.ssd import (
    SSD,
    Component,
    Connection,
    Connector,
    DefaultExperiment,
    ParameterBinding,
    System,
)
from pyssp_standard.ssp import SSP
from pyssp_standard.ssv import SSVElem
from pyssp_standard.standard import ModelicaStandard

from sim.plant.airframe import DEFAULT_AIRFRAME, built_for, load_airframe
from sim.run.config import PAPER_RUNS, RunConfig
from sim.run.fmu_slave import FmuSlave
from sim.run.master import (
    default_fmu,
    make_fmu_command,
    measurement_inputs,
    thrust_names,
)

log = logging.getLogger("sim.system.ssp")

DEFAULT_SSP = Path("build/FunnelMRAC-X8.ssp")
CONTROLLER_FMU = Path("build/FunnelMRAC.fmu")
PLANT_FMU = Path("build/MultirotorPlant.fmu")
CONTROLLER = "controller"
PLANT = "plant"

PLANT_LOGGED: tuple[str, ...] = (
    *(f"com.{a}" for a in "xyz"),
    *(f"ball.{a}" for a in "xyz"),
    "rope.tension",
    "rope.stretch",
)
"""Plant outputs beyond the measurement that the SSD declares (engines record only declared connectors)."""
CONTROLLER_LOGGED: tuple[str, ...] = (
    "error.norm",
    "error.user_norm",
    "funnel.H",
    "funnel.weighted_error",
    "funnel.diameter",
    *(f"ref.{q}.{a}" for q in ("pos", "vel") for a in "xyz"),
)
"""What the engines record of the controller: the tracking error, the funnel (C5: weighted error < diameter) and
the reference model's state (against the plant's, the vehicle's true error)."""
LATENCY = "latency"
"""The controller's parameter for the loop's delay (s), declared in the Jacobi variants."""
JACOBI_SUFFIX = "-jacobi"


@dataclass(frozen=True)
class Interface:
    """What the SSD takes from the two FMUs' modelDescriptions (read once per SSP, never restated here)."""

    measurement: tuple[str, ...]
    """The controller's measurement inputs, which the plant outputs under the same names."""
    controller_units: Mapping[str, str]
    plant_units: Mapping[str, str]
    controller_codes: Mapping[str, int]
    """The controller FMU's ``controller`` enumeration: item name → value."""
    declares_latency: bool
    """Whether the controller FMU has the ``latency`` parameter (the Jacobi variants can declare the delay)."""

    @classmethod
    def of(cls, controller_fmu: Path, plant_fmu: Path) -> Interface:
        with (
            FmuSlave(controller_fmu, validate=False) as ctl,
            FmuSlave(plant_fmu, validate=False) as plant,
        ):
            latency = ctl.variables.get(LATENCY)
            return cls(
                measurement=measurement_inputs(ctl.names("input", ("Real",))),
                controller_units=ctl.units(),
                plant_units=plant.units(),
                controller_codes=ctl.enumeration_items("controller"),
                declares_latency=latency is not None
                and latency.causality == "parameter",
            )


def variant_name(condition: str, controller: str, jacobi: bool = False) -> str:
    return f"{condition}-{controller}{JACOBI_SUFFIX if jacobi else ''}"


def controller_parameters(
    config: RunConfig, codes: Mapping[str, int], latency: float = 0.0
) -> dict[str, float | int | str]:
    """FunnelMRAC.fmu parameters of a run (see the module docstring for why the controller appears twice; ``codes``
    its ``controller`` enumeration); a non-zero ``latency`` (s) is declared to it."""
    params: dict[str, float | int | str] = {
        "controller": codes[config.controller],
        "gains_file": config.gains_file or f"gains/{config.controller}.json",
    }
    if latency:
        params[LATENCY] = latency
    return params


def plant_parameters(config: RunConfig) -> dict[str, float | int | bool]:
    """MultirotorPlant.fmu parameters of a run: what sim.run.master.build_plant takes from the RunConfig."""
    params: dict[str, float | int | bool] = {
        "payload": config.has_payload,
        "step": config.step,
        "substeps": config.substeps,
        "max_rope_strain": config.max_rope_strain,
    }
    if config.has_payload:
        params["payload.elements"] = config.rope_elements
        params.update({f"payload.{k}": v for k, v in config.payload_overrides.items()})
    return params


def _ssv_type(value: float | int | bool | str) -> str:
    if isinstance(value, bool):
        return "Boolean"
    if isinstance(value, int):
        return "Integer"
    return "String" if isinstance(value, str) else "Real"


def _binding(
    name: str, params: Mapping[str, float | int | bool | str]
) -> ParameterBinding:
    ssv = SSVElem(name=name)
    for pname, value in params.items():
        kind = _ssv_type(value)
        text = str(value).lower() if kind == "Boolean" else repr(value)
        if kind == "String":
            text = str(value)
        attrs: dict[str, str] = {"value": text}
        ptype = ParameterType(kind, attrs)
        # pyssp-standard keeps absent optional attributes as None, which lxml cannot write
        ptype.parameter = {k: v for k, v in ptype.parameter.items() if v is not None}
        ssv.parameters.append({"name": pname, "type_name": kind, "type_value": ptype})
    return ParameterBinding(ssv=ssv)


def _connectors(
    inputs: Iterable[str],
    outputs: Iterable[str],
    units: Mapping[str, str],
    integer_outputs: Iterable[str] = (),
) -> list[Connector]:
    """One FMU's connectors, each Real with the unit that FMU declares for it."""
    out = [
        Connector(name=n, kind="input", type_=TypeReal(units.get(n))) for n in inputs
    ]
    out += [
        Connector(name=n, kind="output", type_=TypeReal(units.get(n))) for n in outputs
    ]
    out += [
        Connector(name=n, kind="output", type_=TypeInteger()) for n in integer_outputs
    ]
    return out


def plant_fmu_path(airframe: str) -> Path:
    """The plant FMU of an airframe: build/MultirotorPlant.fmu for the X8, build/MultirotorPlant-<name>.fmu
    otherwise."""
    return built_for(airframe, PLANT_FMU, "build/MultirotorPlant-{name}.fmu")


def ssp_path(airframe: str) -> Path:
    return built_for(airframe, DEFAULT_SSP, "build/FunnelMRAC-{name}.ssp")


def _system(
    config: RunConfig,
    controller_fmu: str,
    plant_fmu: str,
    latency: float,
    iface: Interface,
) -> System:
    af = load_airframe(config.airframe)
    thrusts = thrust_names(af.n_motors)
    system = System(
        name="FunnelMRAC_X8" if af.name == DEFAULT_AIRFRAME else f"FunnelMRAC_{af.name}"
    )
    ctl = Component()
    ctl.name, ctl.component_type = CONTROLLER, "application/x-fmu-sharedlibrary"
    ctl.source = f"resources/{controller_fmu}"
    ctl.connectors = _connectors(
        iface.measurement, (*thrusts, *CONTROLLER_LOGGED), iface.controller_units
    )
    ctl.parameter_bindings = [
        _binding(
            "controller",
            controller_parameters(config, iface.controller_codes, latency),
        )
    ]
    plant = Component()
    plant.name, plant.component_type = PLANT, "application/x-fmu-sharedlibrary"
    plant.source = f"resources/{plant_fmu}"
    plant.connectors = _connectors(
        thrusts, (*iface.measurement, *PLANT_LOGGED), iface.plant_units
    )
    plant.parameter_bindings = [_binding("plant", plant_parameters(config))]
    system.elements = [ctl, plant]
    system.connections = [
        *(
            Connection(
                start_element=CONTROLLER,
                start_connector=n,
                end_element=PLANT,
                end_connector=n,
            )
            for n in thrusts
        ),
        *(
            Connection(
                start_element=PLANT,
                start_connector=n,
                end_element=CONTROLLER,
                end_connector=n,
            )
            for n in iface.measurement
        ),
    ]
    return system


def _fill_ssd(
    ssd: SSD,
    config: RunConfig,
    fmus: tuple[str, str],
    iface: Interface,
    latency: float = 0.0,
) -> None:
    name = load_airframe(config.airframe).name
    exchange = ", Jacobi exchange" if latency else ""
    ssd.name = f"FunnelMRAC-{'X8' if name == DEFAULT_AIRFRAME else name} {config.run_id}{exchange}"
    ssd.version = "1.0"
    ssd.system = _system(config, *fmus, latency, iface)
    exp = DefaultExperiment()
    exp.start_time, exp.stop_time = 0.0, config.stop_time
    ssd.default_experiment = exp


def paper_configs(
    duration: float | None = None, airframe: str = DEFAULT_AIRFRAME
) -> list[RunConfig]:
    kwargs = {} if duration is None else {"duration": duration}
    return [
        RunConfig(condition=c, controller=k, airframe=airframe, **kwargs)  # type: ignore[arg-type]  # duration: a float
        for c, k in PAPER_RUNS
    ]


def write_ssp(
    out: Path = DEFAULT_SSP,
    configs: Iterable[RunConfig] | None = None,
    controller_fmu: Path = CONTROLLER_FMU,
    plant_fmu: Path = PLANT_FMU,
) -> Path:
    """Write the SSP (default: the four paper runs, the first one as SystemStructure.ssd) and validate it."""
    runs = list(configs) if configs is not None else paper_configs()
    airframe = runs[0].airframe
    if any(
        load_airframe(c.airframe).name != load_airframe(airframe).name for c in runs
    ):
        raise ValueError("one SSP holds the runs of one airframe")
    for fmu, how in (
        (controller_fmu, make_fmu_command(airframe)),
        (
            plant_fmu,
            f"python -m sim.system.plant_fmu.build --airframe {airframe} --out {plant_fmu}",
        ),
    ):
        if not fmu.is_file():
            raise FileNotFoundError(
                f"{fmu} is missing: run `{how}` (for the X8: `make ssp`) first"
            )
    fmus = (controller_fmu.name, plant_fmu.name)
    iface = Interface.of(controller_fmu, plant_fmu)
    compensates = iface.declares_latency
    if not compensates:
        log.warning(
            "%s declares no %r parameter: the Jacobi variants cannot declare their one-step delay and fly "
            "uncompensated (rebuild it with `%s`)",
            controller_fmu, LATENCY, make_fmu_command(airframe),
        )  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    out.unlink(missing_ok=True)
    with SSP(out, mode="w") as ssp:
        ssp.add_resource(controller_fmu)
        ssp.add_resource(plant_fmu)
        with ssp.system_structure as ssd:
            _fill_ssd(ssd, runs[0], fmus, iface)
        for config in runs:
            with ssp.variants[variant_name(config.condition, config.controller)] as ssd:
                _fill_ssd(ssd, config, fmus, iface)
            # a Jacobi engine holds the thrusts one communication step late: that step is the loop's latency
            jacobi = variant_name(config.condition, config.controller, jacobi=True)
            with ssp.variants[jacobi] as ssd:
                _fill_ssd(ssd, config, fmus, iface, config.step if compensates else 0.0)
    validate_ssp(out)
    return out


def validate_ssp(path: Path) -> list[str]:
    """Validate every SSD in the archive against the SSP 1.0 schemas shipped with pyssp-standard (the SSD schema,
    and the SSV schema for each inline ParameterSet, which the SSD schema admits as any element); return the
    SSD names. Raises xmlschema.XMLSchemaValidationError naming the file and the offending element."""
    ssd_schema = xmlschema.XMLSchema10(ModelicaStandard.schemas["ssd"])
    ssv_schema = xmlschema.XMLSchema10(ModelicaStandard.schemas["ssv"])
    ssv_tag = f"{{{ModelicaStandard.namespaces['ssv']}}}ParameterSet"
    names: list[str] = []
    with zipfile.ZipFile(path) as zf:
        for name in zf.namelist():
            if not name.endswith(".ssd"):
                continue
            root = ET.fromstring(zf.read(name))
            for schema, elem in [
                (ssd_schema, root),
                *((ssv_schema, e) for e in root.iter(ssv_tag)),
            ]:
                try:
                    schema.validate(elem)
                except xmlschema.XMLSchemaValidationError as exc:
                    raise xmlschema.XMLSchemaValidationError(
                        exc.validator, exc.obj, f"{path}:{name}: {exc.reason}"
                    ) from exc
            names.append(name)
    return names


def run_ssp(
    ssp: Path, condition: str, controller: str, workdir: Path, jacobi: bool = False
) -> Path:
    """A copy of ``ssp`` whose SystemStructure.ssd is the variant of the run (what both engines read); ``jacobi``:
    the variant that declares the Jacobi exchange's one-step delay to the controller."""
    name = variant_name(condition, controller, jacobi)
    variant = f"{name}.ssd"
    out = workdir / f"{name}.ssp"
    with zipfile.ZipFile(ssp) as src:
        if variant not in src.namelist():
            have = sorted(n[:-4] for n in src.namelist() if n.endswith(".ssd"))
            raise KeyError(
                f"{ssp} has no run {condition}/{controller} (no {variant}); it has {', '.join(have)}"
            )
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
            for name in src.namelist():
                data = src.read(variant if name == "SystemStructure.ssd" else name)
                dst.writestr(name, data)
    return out


def bound_latency(ssp: Path) -> float:
    """The ``latency`` (s) SystemStructure.ssd binds on the controller, 0 when it binds none."""
    ssv = ModelicaStandard.namespaces["ssv"]
    with zipfile.ZipFile(ssp) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
    for param in root.iter(f"{{{ssv}}}Parameter"):
        if param.get("name") == LATENCY:
            real = param.find(f"{{{ssv}}}Real")
            if real is not None:
                return float(real.get("value", "0"))
    return 0.0


def rewritten_for_step(ssp: Path, step: float, airframe: str, workdir: Path) -> Path:
    """The paper runs of ``ssp`` (built for ``airframe``) at another communication step, the controller's tick and
    the plant's solver step alike: the same two FMUs, taken from its resources/, in a new SSP under ``workdir``."""
    with zipfile.ZipFile(ssp) as zf:
        fmus = [
            n
            for n in zf.namelist()
            if n.startswith("resources/") and n.endswith(".fmu")
        ]
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
        zf.extractall(workdir, members=fmus)
    sources = {
        c.get("name"): c.get("source", "")
        for c in root.iter(f"{{{ModelicaStandard.namespaces['ssd']}}}Component")
    }
    controller = workdir / sources[CONTROLLER]
    plant = workdir / sources[PLANT]
    configs = [
        RunConfig(condition=c, controller=k, step=step, airframe=airframe)
        for c, k in PAPER_RUNS
    ]
    return write_ssp(workdir / f"step-{step:g}-{ssp.name}", configs, controller, plant)


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m sim.system.ssp",
        description="Write and validate build/FunnelMRAC-X8.ssp from build/FunnelMRAC.fmu and "
        "build/MultirotorPlant.fmu.",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="default build/FunnelMRAC-X8.ssp (X8), build/FunnelMRAC-<name>.ssp",
    )
    parser.add_argument(
        "--airframe",
        default=DEFAULT_AIRFRAME,
        help="its controller FMU build/FunnelMRAC[-<name>].fmu and plant FMU build/MultirotorPlant[-<name>].fmu",
    )
    args = parser.parse_args(argv)
    path = write_ssp(
        args.out or ssp_path(args.airframe),
        paper_configs(airframe=args.airframe),
        default_fmu(args.airframe),
        plant_fmu_path(args.airframe),
    )
    print(f"{path}: {', '.join(validate_ssp(path))} valid against SSP 1.0")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
