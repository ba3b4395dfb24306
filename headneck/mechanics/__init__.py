"""The mechanics: the model and its numerics (SI units).

``params`` (parameter files -> ``ParameterSet``, the one scale table ``SCALE_FACTORS``),
``laws`` (law ids and constants by name), ``limits`` (run-size bounds), ``model``
(``compile_model`` -> the immutable ``Model`` arrays), the numba kernels ``kinematics``,
``elements``, ``facets``, ``dynamics``, ``integrators`` (pure functions of options, model arrays,
scratch, state and inputs), ``simulator`` (``Simulator``, ``simulate``) and ``outputs`` (output
names and their evaluation), and the verification helpers ``energy`` and ``reference``.

Imports the top-level ``errors`` and ``schema`` and, for the result type, ``analysis.report``;
nothing else of the package. Nothing is imported here: ``import headneck.mechanics.params`` does
not load numba.
"""
