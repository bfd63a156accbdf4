"""Provenance stamps for stored results: the git commit of the dembody source and whether it was edited."""

from __future__ import annotations

import subprocess
from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the dembody package folder


def git_commit(short: bool = True) -> str | None:
    """Commit (abbreviated unless `short` is False) of the git checkout holding the dembody package,
    or None when it is not in a checkout or git is missing."""
    cmd = ["git", "rev-parse", *(["--short"] if short else []), "HEAD"]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=_PACKAGE_DIR, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return (out.stdout.strip() or None) if out.returncode == 0 else None


def source_tree_dirty() -> bool | None:
    """True when the dembody package folder has uncommitted changes, None when that is unknown."""
    try:
        out = subprocess.run(["git", "status", "--porcelain", "--", "."], capture_output=True, text=True,
                             cwd=_PACKAGE_DIR, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return bool(out.stdout.strip()) if out.returncode == 0 else None
