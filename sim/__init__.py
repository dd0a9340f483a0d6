"""The X8 funnel-MRAC experiment, one subpackage per concern: the vehicle and its exudyn plant (``plant``), one
run flown by the co-simulation master and what it records (``run``), metrics, claims and the report (``report``),
the closed loop as an FMI system (``system``), studies beyond the paper's report (``analysis``) and campaigns and
the gain tuner on Dask (``campaign``). At the top level only what all of them share: the command line (``cli``;
``python -m sim`` or ``funnel-sim``), the result records' JSON rendering (``records``, used by ``run`` and
``report``) and the lookup of this workspace's compiled programs (``programs``, used by ``plant`` and ``run``)."""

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
