"""The analysis of recorded signals: numpy (and matplotlib for figures) only, never the model,
the kernels or numba, so that a tool with recorded signals alone (crashsim) can report and draw.

``report`` (the one result type ``Result`` and the run report: peaks, guarded criteria,
results.csv, units.csv, summary.json, the printed summary), ``criteria`` (HIC, Nij, NIC, Nkm),
``filters`` (SAE J211 CFC filters), ``tissue`` (tissue loads from recorded outputs),
``plotting`` and ``plotjobs`` (figures, drawn in helper processes) and ``serialize`` (JSON).

Imports nothing outside this room. Nothing is imported here.
"""
