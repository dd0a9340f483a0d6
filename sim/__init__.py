"""The X8 funnel-MRAC experiment: the exudyn plant (``plant``, ``vehicle``), the controller FMU wrapper
(``fmu_slave``), the co-simulation master (``master``; what a run is: ``runs``; what it records: ``run_record``),
metrics and claims (``metrics``, ``claims``), the report (``results`` read back, ``summary``, ``figures``, tied
together by ``report``) and the command line (``cli``; ``python -m sim`` or ``funnel-sim``)."""

import os as _os
import sys as _sys

# exudyn's module without range checks and with AVX2 (`exudynCPPfast`, same version and model): ≈ 17 % fewer
# instructions per plant step (docs/performance.md, "exudyn's fast module"). It is chosen here, before anything
# in the package imports exudyn; a process that said otherwise (sys.exudynFast, or EXUDYN_MODULE set to any value,
# e.g. EXUDYN_MODULE=checked for the range-checked module while debugging a model) is left alone.
if not hasattr(_sys, "exudynFast") and "EXUDYN_MODULE" not in _os.environ:
    _sys.exudynFast = True  # type: ignore[attr-defined]
