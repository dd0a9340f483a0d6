"""The exudyn X8 plant as an FMI 2.0 Co-Simulation FMU (``X8Plant.fmu``), packaged with pythonfmu.

``X8Plant.py`` is the slave (pythonfmu imports it from the FMU's resources/ at run time, so it is a top-level
script, not a module of this package); ``build`` stages it with ``sim/plant/exudyn_plant.py`` and
``sim/plant/vehicle.py`` and writes ``build/X8Plant.fmu`` (``make plant-fmu``).
"""
