"""One padding policy for cutting a batch into equal pieces, used by blocks, chunks, device
shards and process pieces alike: pieces of equal size, the last ending at the batch's end and
overlapping the one before (the overlapped states computed twice, kept once); only a batch
smaller than one piece is completed with copies of its last state. No filler state is ever
invented, so no NaN or singular filler enters a solve.
"""

import numpy as np


def piece_layout(n: int, most: int, *, even: bool = False) -> tuple[int, int]:
    """``(count, size)`` of the equal pieces of at most ``most`` states that cover ``n``
    (``size`` rounded up to even if asked: odd sizes cost XLA's CPU loops their vectorisation).
    """
    count = -(-n // most)
    size = -(-n // count)
    return count, (size + size % 2 if even else size)


def piece_starts(n: int, count: int, size: int) -> np.ndarray:
    """First state of each piece: ``i · size``, the last ones shifted back to end at ``n``."""
    return np.minimum(np.arange(count) * size, max(n - size, 0))


def piece_rows(n: int, count: int, size: int) -> np.ndarray:
    """The state at each of the ``count · size`` positions of the pieces (the policy above)."""
    rows = piece_starts(n, count, size)[:, None] + np.arange(size)[None, :]
    return np.minimum(rows, n - 1).reshape(-1)


def kept_positions(n: int, count: int, size: int) -> np.ndarray:
    """For each of the ``n`` states, the position in the pieces whose result it keeps."""
    state = np.arange(n)
    piece = np.minimum(state // size, count - 1)
    return piece * size + state - piece_starts(n, count, size)[piece]


def pieces_for(n: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` states cut into ``count`` equal pieces (one per device or process): the state at
    each position, ``(count, size)``, and for each state the position whose result it keeps."""
    size = -(-n // count)
    return piece_rows(n, count, size).reshape(count, size), kept_positions(n, count, size)
