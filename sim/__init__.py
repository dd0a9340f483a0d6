"""The X8 funnel-MRAC experiment: the exudyn plant (``plant``, ``vehicle``), the controller FMU wrapper
(``fmu_slave``), the co-simulation master (``master``; what a run is: ``runs``; what it records: ``run_record``),
metrics and claims (``metrics``, ``claims``), the report (``results`` read back, ``summary``, ``figures``, tied
together by ``report``) and the command line (``cli``; ``python -m sim`` or ``funnel-sim``)."""
