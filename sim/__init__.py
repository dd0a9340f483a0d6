"""The X8 funnel-MRAC experiment: the exudyn plant (``plant``, ``vehicle``), the controller FMU wrapper
(``fmu_slave``), the co-simulation master (``master``, ``missions``), metrics and claims (``metrics``), the report
(``report``) and the command line (``cli``; ``python -m sim``)."""
