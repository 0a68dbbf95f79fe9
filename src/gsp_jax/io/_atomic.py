"""Atomic writes: a file is written beside its path and renamed onto it, so that a failure or
Ctrl-C part-way leaves what was there before, never a truncated file."""

import os
import uuid
from contextlib import contextmanager
from pathlib import Path


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process: alive
        return True
    return True


def remove_leftovers(path: Path) -> None:
    """Remove the temporary files a killed run (SIGKILL, power loss) left beside ``path``:
    ``.{name}.{pid}-{hex}.tmp`` whose process is gone. A live process's file is left alone, so
    two runs writing one output do not break each other."""
    for tmp in path.parent.glob(f".{glob_escape(path.name)}.*.tmp"):
        pid = tmp.name[len(path.name) + 2 :].split("-", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            tmp.unlink(missing_ok=True)


def glob_escape(name: str) -> str:
    """``name`` with glob's special characters taken literally."""
    return "".join(f"[{c}]" if c in "*?[" else c for c in name)


def probe_folder(folder: Path) -> None:
    """``OSError`` unless a file can be created in ``folder`` (an existing folder): tried, not
    judged from permission bits, which say nothing of read-only file systems, ACLs or root."""
    probe = folder / f".gsp-jax-probe.{os.getpid()}-{uuid.uuid4().hex[:12]}.tmp"
    fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.close(fd)
    probe.unlink()


@contextmanager
def replacing(path: Path, newline: str | None = None, *, binary: bool = False):
    """A file that replaces ``path`` only once it is fully written: it is written beside
    ``path`` (same folder, so same file system) and renamed onto it with ``os.replace``, so a
    failure part-way, Ctrl-C included, leaves an existing file as it was and no partial file
    behind; what a killed run left beside it is removed first (`remove_leftovers`). Text
    unless ``binary``; ``newline`` as for `open` (``""`` for the csv module). An ``OSError``
    names ``path``, not the temporary file."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_leftovers(path)
        tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:12]}.tmp")
        # 0o666 less the umask, as open() would give; tempfile's files are private (0o600).
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as err:
        raise OSError(err.errno, f"cannot write {path}: {err.strerror}") from None
    try:
        with os.fdopen(fd, "wb" if binary else "w", newline=None if binary else newline) as f:
            yield f
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
