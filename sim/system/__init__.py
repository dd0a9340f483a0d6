"""The closed loop as an FMI system: the exudyn plant packaged as an FMU (``plant_fmu``), both FMUs as an SSP
(``ssp``) and the co-simulation engines that fly it (``engines``, its options in ``args``;
``python -m sim system``)."""
