"""Atomic file writing and output-folder checks: nothing already written is lost or half-written."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


class OutputError(OSError):
    """An output folder or file that cannot be used."""


def ensure_writable_folder(path: str | Path) -> Path:
    """Create `path` if needed and prove it is writable; raises OutputError naming the folder."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-", delete=True):
            pass
    except OSError as err:
        raise OutputError(f"output folder {str(path)!r} cannot be written: {err.strerror or err}") from None
    return path


def check_writable_folder(path: str | Path) -> None:
    """Raise OutputError unless `path` exists as a writable folder or could be created as one;
    creates nothing."""
    path = Path(path).absolute()
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"output folder {str(path)!r} cannot be written: {str(probe)!r} is not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=probe, prefix=".write-test-", delete=True):
            pass
    except OSError as err:
        raise OutputError(f"output folder {str(path)!r} cannot be written: {err.strerror or err}") from None


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write `data` to `path` through a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        give_default_permissions(tmp)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Text version of `atomic_write_bytes` (UTF-8)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def current_umask() -> int:
    """The process's file-mode creation mask: read from /proc where it can be (Linux), so no other
    thread sees a changed umask; elsewhere set and restored at once."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    umask = os.umask(0o022)
    os.umask(umask)
    return umask


def give_default_permissions(path: str | Path) -> None:
    """Set `path` to the permissions a plain open() would give (0666 less the umask): mkstemp makes
    its files 0600, which would hide results from other users once renamed into place."""
    os.chmod(path, 0o666 & ~current_umask())


def temporary_sibling(path: str | Path, suffix: str) -> Path:
    """A fresh temporary path next to `path` ending in `suffix`, for writers that need a file name
    (meshio, matplotlib), with the default permissions (`give_default_permissions`) so the file keeps
    them when renamed into place."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=suffix)
    os.close(fd)
    try:
        give_default_permissions(tmp)
    except BaseException:
        os.unlink(tmp)
        raise
    return Path(tmp)
