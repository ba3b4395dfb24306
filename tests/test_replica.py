"""reber1979 as the paper's model: the Run 3 table is generated from the runs (no hand edits),
and its numbers are the model's."""
import re

import numpy as np
import pytest

from headneck.analysis import tissue
from headneck.validation import generate_report, replica


@pytest.mark.slow
def test_run3_table_is_generated_from_the_runs(tmp_path, model):
    md = generate_report(tmp_path, model=model, paper_cases=("ewing-thomas-1972",), subjects=(),
                         verification=False, log=lambda s: None)
    text = md.read_text()
    assert "number by number" in text and "#### Targets, and the variants tried" in text
    paper = replica.run3(replica.SETS[0])
    th, t = paper.excursion()
    row = next(line for line in text.splitlines() if line.startswith("| time of the largest spinal excursion"))
    assert f"{t * 1e3:.0f} ms, {np.degrees(th):.0f}°" in row.split("|")[3]
    lig = tissue.most_loaded(paper.result, "ligament", 1)[0]
    assert f"{lig.peak_stress / 1e6:.2f} MPa ({lig.name})" in text
    # one row of targets per variant tried, each with 5 verdicts
    rows = [l for l in text.splitlines() if any(l.startswith(f"| {v.label}") for v in replica.VARIANTS)]
    assert len(rows) >= len(replica.VARIANTS)
    assert all(len(re.findall(r"[✓✗]", r)) == 5 for r in rows[-len(replica.VARIANTS):])


@pytest.mark.slow
def test_without_the_chin_chest_contact_the_head_passes_into_the_torso():
    """The report's reason for showing Run 3 with and without the optional group."""
    without, with_ = (replica.run3(v) for v in replica.SETS[:2])
    assert without.penetration[0] > 0.05 and with_.penetration[0] < 0.03, \
        (without.penetration, with_.penetration)
