"""The X8 funnel-MRAC experiment: the exudyn plant (``plant``, ``vehicle``), the controller FMU wrapper
(``fmu_slave``), the co-simulation master (``master``; what a run is: ``runs``; what it records: ``run_record``),
metrics and claims (``metrics``, ``claims``), the report (``results`` read back, ``summary``, ``figures``, tied
together by ``report``) and the command line (``cli``; ``python -m sim`` or ``funnel-sim``)."""

import os as _os
import sys as _sys

# exudyn's module without range checks and with AVX2 (`exudynCPPfast`, same version and model) costs ≈ 17 % fewer
# instructions per plant step but is opt-in: its sums round differently (off-nominal flights move by ≈ 1e-9 m, so
# CSVs are no longer bit-identical to the checked module's), a bad index in a model crashes instead of raising,
# and it does not count allocations, which silences exudyn's allocation warning without removing its cause
# (docs/performance.md, "exudyn's fast module"). EXUDYN_MODULE=fast selects it before anything imports exudyn;
# a process that set sys.exudynFast itself is left alone.
if _os.environ.get("EXUDYN_MODULE") == "fast" and not hasattr(_sys, "exudynFast"):
    _sys.exudynFast = True  # type: ignore[attr-defined]  # exudyn reads this flag on sys
