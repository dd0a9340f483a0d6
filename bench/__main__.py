"""``python -m bench``: every benchmark of issue 5, then build/bench.json and the table.

Rust figures first (criterion uses one thread; cargo may build with every core), then the process pins itself to
one CPU for the Python figures, so the mission real-time factor is a one-core figure as the target states.
"""

import os
import sys

# One thread per numeric library, before numpy is imported: the one-core figures must not hide a second core.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from bench.cli import main  # noqa: E402 - only after the thread limits above

if __name__ == "__main__":
    sys.exit(main())
