"""Support package of the HeadNeck FMU slave (fmu_src/headneck_fmu.py).

The name is unique on purpose: pythonfmu FMUs share one interpreter and one ``sys.modules``
(pythonfmu #228), so an FMU's modules must not clash with those of other FMUs (sled, seat).

Modules: ``slave`` (the Fmi2Slave implementation: the FMI state machine, variables, statuses,
FMU states), ``models`` (model building: parameter files and sets, scaling, the compiled-model
cache, the Simulator and its output map), ``codec`` (exact FMU-state serialisation),
``naming`` (descriptions and units, shared by the slave and build/build_fmus.py),
``runtime`` (which Python environment the FMU uses; status reporting to the binary's shim).
"""
