"""Validation report (``headneck validate``): the paper's runs, the NBDL 15 g subjects, step
convergence and the energy balance, written as one generated Markdown file with its figures.

:func:`generate_report` runs every case and writes ``<out>/validation.md`` and the PNG figures
into ``<out>/validation/``. The Markdown is generated, never edited by hand; the one hand-written
part, the analysis of why the model misses the NBDL targets, is read verbatim from
``validation_notes.md`` (:func:`notes_path`).

The building blocks are library functions with SI inputs and outputs:

- :func:`nrms`: normalised RMS error RMS(model − reference) / range(reference) over a window.
- :func:`nbdl_traces`, :func:`compare_nbdl`: the model against one NBDL subject.
- :func:`convergence_study`: RK4 at several steps against the adaptive reference.
- :func:`energy_balance`: input work = kinetic + elastic + contact + dissipated energy.
- the output table (from :data:`headneck.mechanics.outputs.OUTPUT_PATTERNS`): every output name pattern, unit and meaning.

Tissue loads (time above the 0.5 MPa damage limit, the elements exceeding it, disk loads,
contacts, cord strain) come from :mod:`headneck.analysis.tissue`.
"""
from ..mechanics.outputs import OUTPUT_PATTERNS, output_pattern  # documented here too
from .targets import DEG, PAPER_CASES, RECORD_DT, NRMS_WINDOW, TARGET_ROT_REL, TARGET_ROT_TIME, TARGET_ARES_REL, CONVERGENCE_STEPS, REFERENCE_DURATION, CONVERGENCE_OUTPUTS, CONVERGENCE_CASES, NBDL_STATS, NBDL_QUANTITIES, NOTES_FILE, FIG_DIR, COMMAND
from .metrics import nrms
from .cases import run_scenario, relative_kinematics, nbdl_traces, QuantityComparison, NBDLComparison, compare_nbdl, Convergence, convergence_study, EnergyBalance, energy_balance
from .figures import fig_run1, fig_run2, fig_run3_kinematics, fig_elements, fig_disks, fig_cord, fig_energy, fig_nbdl
from .report import notes_path, generate_report

__all__ = ['OUTPUT_PATTERNS', 'output_pattern', 'DEG', 'PAPER_CASES', 'RECORD_DT', 'NRMS_WINDOW', 'TARGET_ROT_REL', 'TARGET_ROT_TIME', 'TARGET_ARES_REL', 'CONVERGENCE_STEPS', 'REFERENCE_DURATION', 'CONVERGENCE_OUTPUTS', 'CONVERGENCE_CASES', 'NBDL_STATS', 'NBDL_QUANTITIES', 'NOTES_FILE', 'FIG_DIR', 'COMMAND', 'nrms', 'run_scenario', 'relative_kinematics', 'nbdl_traces', 'QuantityComparison', 'NBDLComparison', 'compare_nbdl', 'Convergence', 'convergence_study', 'EnergyBalance', 'energy_balance', 'fig_run1', 'fig_run2', 'fig_run3_kinematics', 'fig_elements', 'fig_disks', 'fig_cord', 'fig_energy', 'fig_nbdl', 'notes_path', 'generate_report']
