"""Atomic writes: a file is written beside its path and renamed onto it, so that a failure or
Ctrl-C part-way leaves what was there before, never a truncated file."""

import os
import uuid
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def replacing(path: Path, newline: str | None = None, *, binary: bool = False):
    """A file that replaces ``path`` only once it is fully written: it is written beside
    ``path`` (same folder, so same file system) and renamed onto it with ``os.replace``, so a
    failure part-way, Ctrl-C included, leaves an existing file as it was and no partial file
    behind. Text unless ``binary``; ``newline`` as for `open` (``""`` for the csv
    module)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")
    # 0o666 less the umask, as open() would give; tempfile's files are private (0o600).
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb" if binary else "w", newline=None if binary else newline) as f:
            yield f
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


#: The buildability columns of a forces CSV, after ``within_stroke``: two flags (0/1), then
#: the largest base and platform joint angles (rad) and the leg clearance (m) of each row.
