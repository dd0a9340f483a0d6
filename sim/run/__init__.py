"""One run: what it is (``config``), the controller FMU (``fmu_slave``), the master that flies it against the
plant (``master``), and what it leaves behind: the per-step log (``log``, written as CSV by ``csv_writer``, its
numpy fallback ``g10``), the JSON sidecar (``record``) and the rope's node positions (``rope_series``)."""
