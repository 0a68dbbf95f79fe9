"""Writing a figure to disk, atomically."""

from pathlib import Path

from matplotlib.figure import Figure


def save(fig: Figure, path) -> Path:
    """Write a figure to ``path`` (format by its suffix: PNG, PDF, SVG, ...; PNG without one),
    creating folders; returns the path. Atomic, like the result files: the image is written
    to a temporary file beside ``path`` and renamed onto it, so a failure or Ctrl-C part-way
    leaves neither a truncated image nor the temporary file."""
    from ..io._atomic import replacing

    path = Path(path)
    fmt = path.suffix[1:].lower() or "png"  # the temporary file's name has no say
    with replacing(path, binary=True) as f:
        fig.savefig(f, format=fmt, dpi=120)
    return path
