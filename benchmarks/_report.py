"""The one way a benchmark hands in its numbers: the JSON report printed and written to a file."""
from __future__ import annotations

import json
from pathlib import Path


def emit(report: dict, path: Path) -> int:
    """Print ``report`` as indented JSON and write it to ``path`` (folders made); returns 0, the
    benchmark's exit status."""
    text = json.dumps(report, indent=2)
    print(text)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + "\n")
    return 0
