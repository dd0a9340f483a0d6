"""The exudyn plant of an airframe (default the X8) as an FMI 2.0 Co-Simulation FMU (``MultirotorPlant.fmu``),
packaged with pythonfmu.

``plant_slave.py`` is the slave (pythonfmu imports it from the FMU's resources/ at run time, so it is a top-level
script, not a module of this package); ``build`` stages it with ``sim/plant/exudyn_plant.py`` and
``sim/plant/vehicle.py`` and writes ``build/MultirotorPlant.fmu`` (``make plant-fmu``).
"""
