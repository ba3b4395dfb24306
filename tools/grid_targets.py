"""The 32 NBDL targets (headneck.validation.volunteers.targets) counted at every point of the
calibration grid (headneck.validation.calibration.GRID, or a JSON file of the same keys), on
top of tools/variants.py specs: whether a grid point the objective passes over meets more
targets (docs/validation_notes.md, session 13). A probe, not shipped.

    python tools/grid_targets.py [GRID.json] [VARIANT ...]     (two processes, ~7 s a point)

GRID.json: {"delay": [...], "flex": [...], "ext": [...], "tau": [...], "vmax": [...]} (s, -, -,
s, optimal lengths per s), the order of calibration.variant's arguments.
"""
from __future__ import annotations

import itertools
import json
import sys
from multiprocessing import Pool
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import variants as V  # noqa: E402  (tools/ is not a package)

from headneck import compile_model  # noqa: E402
from headneck.nbdl import list_subjects  # noqa: E402
from headneck.validation import calibration as C  # noqa: E402


def count(job) -> tuple[tuple, list[int]]:
    """(grid point, targets met per subject) of one grid point on top of the specs."""
    point, specs = job
    model = compile_model(C.variant(V.apply("active", specs), *point))
    return point, [met for _, met in C.scores(model, list_subjects()).values()]


def main(argv: list[str]) -> int:
    grid = C.GRID
    if argv and argv[0].endswith(".json"):
        grid, argv = json.loads(Path(argv[0]).read_text()), argv[1:]
    V.apply("active", argv)                            # a bad spec fails before the runs
    points = list(itertools.product(*grid.values()))
    out = []
    with Pool(2) as pool:
        for i, (point, met) in enumerate(pool.imap_unordered(count, [(p, argv) for p in points])):
            out.append((sum(met), point, met))
            print(f"{i + 1}/{len(points)} {point} {sum(met)} {met}", flush=True)
    print("best (" + ", ".join(grid) + "): targets met, per subject")
    for n, point, met in sorted(out, key=lambda r: -r[0])[:10]:
        print(f"  {point} {n} {met}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
