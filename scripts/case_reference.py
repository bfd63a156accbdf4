"""Write docs/case_reference.md from the case schema (same as `python -m dembody.io.case_reference`)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dembody.io.case_reference import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
