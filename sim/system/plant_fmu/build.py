"""``python -m sim.system.plant_fmu.build``: package the exudyn plant as ``build/MultirotorPlant.fmu`` with
pythonfmu (``--airframe quad --out build/MultirotorPlant-quad.fmu``: the plant of another airframe, its own thrust
inputs).

The FMU carries the slave script, a copy of the plant's modules (``sim/plant/exudyn_plant.py``,
``sim/plant/vehicle.py``, ``sim/plant/airframe.py`` and the ``sim/programs.py`` it imports) as the package
:data:`PACKAGE`, the airframe files it needs (``config/airframes/``) with the checker's verdicts on them
(``config/airframes/checked/``: the FMU has no ``funnel-mrac`` to run, and its files are fixed when it is built) and
``plant_airframe.txt`` naming its airframe in resources/; pythonfmu's ``binaries/linux64/MultirotorPlant.so`` runs
them in the Python of the process that loads the FMU (see docs/fmi-system.md, "Runtime needs of
MultirotorPlant.fmu"). pythonfmu writes no units, so they are added to the
modelDescription afterwards from the slave's variable table.

The copies are not a package named ``sim``: pythonfmu puts resources/ first on ``sys.path`` and leaves it there, so
a ``sim`` in it would shadow this project's in every process the loading one starts afterwards (a Dask worker
importing ``sim.campaign`` found only the plant modules).
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from pythonfmu.builder import FmuBuilder

from sim.plant.airframe import (
    DEFAULT_AIRFRAME,
    AirframeError,
    airframe_path,
    load_airframe,
    save_verdict,
)

HERE = Path(__file__).resolve().parent
SIM = HERE.parents[1]
SLAVE = HERE / "plant_slave.py"
PLANT_MODULES = (
    "__init__.py",
    "programs.py",
    "plant/__init__.py",
    "plant/exudyn_plant.py",
    "plant/vehicle.py",
    "plant/airframe.py",
)
PACKAGE = "plant_sim"
"""The package the FMU's copies of the plant modules form (their ``from sim.`` imports rewritten to it)."""
_SIM_IMPORT = re.compile(r"^(\s*)from sim\.", re.MULTILINE)


def _copy_as_package(source: Path, dest: Path) -> None:
    """``source`` with its imports of ``sim.…`` rewritten to :data:`PACKAGE`."""
    dest.write_text(_SIM_IMPORT.sub(rf"\1from {PACKAGE}.", source.read_text()))


DEFAULT_OUT = Path("build/MultirotorPlant.fmu")


def complete_model_description(
    model_description: bytes, units: dict[str, str]
) -> bytes:
    """pythonfmu's modelDescription plus what it does not write: ``unit`` on every Real that has one, the
    UnitDefinitions, and ModelStructure/InitialUnknowns (every output; FMI 2.0 requires them for
    initial = calculated outputs)."""
    root = ET.fromstring(model_description)
    used = sorted({u for u in units.values() if u})
    unit_defs = ET.Element("UnitDefinitions")
    for u in used:
        ET.SubElement(unit_defs, "Unit", name=u)
    # FMI 2.0 schema order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
    cs = root.find("CoSimulation")
    if cs is None:
        raise ValueError("pythonfmu wrote no CoSimulation element")
    cs_index = list(root).index(cs)
    root.insert(cs_index + 1, unit_defs)
    for sv in root.iter("ScalarVariable"):
        unit = units.get(sv.get("name", ""), "")
        real = sv.find("Real")
        if unit and real is not None:
            real.set("unit", unit)
    structure = root.find("ModelStructure")
    if structure is None:
        raise ValueError("pythonfmu wrote no ModelStructure element")
    outputs = structure.find("Outputs")
    if outputs is not None and structure.find("InitialUnknowns") is None:
        initial = ET.Element("InitialUnknowns")
        for unknown in outputs:
            ET.SubElement(initial, "Unknown", index=unknown.get("index", ""))
        structure.insert(list(structure).index(outputs) + 1, initial)
    xml: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    return xml


def build(out: Path = DEFAULT_OUT, airframe: str = DEFAULT_AIRFRAME) -> Path:
    """Write the plant FMU of ``airframe`` (a name in config/airframes/ or a file) to ``out``; return its path."""
    from sim.system.plant_fmu.plant_slave import AIRFRAME_RESOURCE, units

    af = load_airframe(airframe)  # refused here, before anything is packaged
    out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="plant_fmu_") as tmp:
        stage = Path(tmp) / PACKAGE
        stage.mkdir()
        for name in PLANT_MODULES:
            (stage / name).parent.mkdir(exist_ok=True)
            _copy_as_package(SIM / name, stage / name)
        slave = Path(tmp) / "script" / SLAVE.name
        slave.parent.mkdir()
        _copy_as_package(SLAVE, slave)
        # sim/plant/airframe.py finds named airframes in ../config/airframes: the X8 (the default vehicle) and this one
        frames = Path(tmp) / "config" / "airframes"
        frames.mkdir(parents=True)
        shutil.copy2(
            airframe_path(DEFAULT_AIRFRAME), frames / f"{DEFAULT_AIRFRAME}.json"
        )
        shutil.copy2(airframe_path(airframe), frames / f"{af.name}.json")
        for packaged in sorted(frames.glob("*.json")):
            save_verdict(packaged)
        named = Path(tmp) / AIRFRAME_RESOURCE
        named.write_text(af.name + "\n")
        raw = Path(tmp) / "raw.fmu"
        # pythonfmu imports the slave to read its variables: the staged package must be importable meanwhile
        sys.path.insert(0, tmp)
        try:
            FmuBuilder.build_FMU(
                slave,
                dest=raw,
                project_files=[stage, frames.parent, named],
                canGetAndSetFMUstate=False,
                needsExecutionTool=True,
            )
        finally:
            sys.path.remove(tmp)
            for module in [m for m in sys.modules if m.split(".")[0] == PACKAGE]:
                del sys.modules[module]
        tmp_out = out.with_suffix(".fmu.tmp")
        with (
            zipfile.ZipFile(raw) as src,
            zipfile.ZipFile(tmp_out, "w", zipfile.ZIP_DEFLATED) as dst,
        ):
            for info in src.infolist():
                # pythonfmu also ships a Windows binary; only linux64 is built and tested here.
                if info.filename.startswith("binaries/win64/"):
                    continue
                data = src.read(info)
                if info.filename == "modelDescription.xml":
                    data = complete_model_description(data, units(af.n_motors))
                dst.writestr(info.filename, data)
        tmp_out.replace(out)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sim.system.plant_fmu.build", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument(
        "--airframe",
        default=DEFAULT_AIRFRAME,
        help="the plant's vehicle: a name in config/airframes/ or a file (default x8)",
    )
    args = parser.parse_args(argv)
    try:
        print(build(args.out, args.airframe))
    except AirframeError as exc:
        parser.error(str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
