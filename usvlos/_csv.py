"""The rows of a table as CSV bytes, exactly as pandas' ``to_csv`` writes them, many times
faster: the sweep store's row format (:mod:`usvlos.sweep`).

Integers in decimal, floats as their shortest round-trip ``repr``, NaN as an empty field,
fields joined by commas, each row ended by a newline: ``frame.to_csv(header=False,
index=False, lineterminator="\\n")``, so that ``pandas.read_csv`` reads a table back to the
last bit and a store's bytes do not depend on how they were written.
"""

from __future__ import annotations

import itertools

import numba
import numpy as np

from usvlos._lazy import pandas as pd

try:
    import orjson as _orjson
except ImportError:                          # pragma: no cover - orjson is a dependency
    _orjson = None

__all__ = ["csv_bytes"]


def csv_bytes(columns):
    """The rows of a table as CSV bytes, exactly as pandas' ``to_csv(header=False,
    index=False, lineterminator="\\n")`` writes them (integers in decimal, floats as their
    shortest round-trip ``repr``, NaN as an empty field), but many times faster.

    ``columns`` is a DataFrame, or a mapping of names to 1-D integer or float arrays of one
    length. Each run of adjacent columns of one kind (integer or float) is one 2-D block,
    written by orjson in one call; :func:`_interleave` then lays the blocks' rows side by
    side, NaN (orjson's ``null``) as an empty field, and the fields orjson spells otherwise
    than ``repr`` (see ``_REPR_BELOW``) in ``repr``'s spelling. Without orjson every field
    is written by ``str`` or ``repr``: the same bytes.

    Examples
    --------
    >>> import numpy as np
    >>> csv_bytes({"run": np.arange(3), "x": np.array([0.1, np.nan, 1e-05])})
    b'0,0.1\\n1,\\n2,1e-05\\n'
    """
    if isinstance(columns, pd.DataFrame):
        arrays = [columns[c].to_numpy() for c in columns.columns]
    else:
        arrays = [np.asarray(a) for a in columns.values()]
    for a in arrays:
        if a.dtype.kind not in "iuf":
            raise TypeError(f"cannot write a column of dtype {a.dtype} (integer or float)")
    n = arrays[0].shape[0] if arrays else 0
    if _orjson is None or n == 0 or any(a.dtype.kind == "u" for a in arrays):
        return _csv_bytes_slowly(arrays)
    blocks = [np.column_stack([a.astype(np.int64 if whole else np.float64, copy=False)
                               for a in run])
              for whole, run in itertools.groupby(arrays, key=_is_int)]
    texts = [_orjson.dumps(b, option=_orjson.OPT_SERIALIZE_NUMPY) for b in blocks]
    widths = np.array([b.shape[1] for b in blocks], dtype=np.int64)
    starts = np.cumsum([0] + [len(t) for t in texts[:-1]], dtype=np.int64) + 2   # past "[["
    patch = np.full((n, len(arrays)), -1, dtype=np.int64)
    spelled = []
    col = 0
    for b in blocks:
        if b.dtype.kind == "f":
            mag = np.abs(b)
            odd = np.isinf(b) | ((mag < _REPR_BELOW) & (mag > 0.0))
            for i, j in zip(*(ix.tolist() for ix in np.nonzero(odd))):
                patch[i, col + j] = len(spelled)
                spelled.append(float.__repr__(float(b[i, j])).encode("ascii"))
        col += b.shape[1]
    offsets = np.cumsum([0] + [len(s) for s in spelled], dtype=np.int64)
    out = _interleave(np.frombuffer(b"".join(texts), dtype=np.uint8), starts, widths, n,
                      patch, np.frombuffer(b"".join(spelled), dtype=np.uint8), offsets)
    return out.tobytes()


def _csv_bytes_slowly(arrays):
    """:func:`csv_bytes` by ``str`` and ``repr`` alone (without orjson, or for uint64)."""
    rows = zip(*(a.tolist() if _is_int(a) else map(_float_text, a.astype(np.float64).tolist())
                 for a in arrays))
    return "".join(",".join(map(str, row)) + "\n" for row in rows).encode("ascii")


def _is_int(a):
    return a.dtype.kind in "iu"


_COMMA, _CLOSE, _NEWLINE, _NULL = ord(","), ord("]"), ord("\n"), ord("n")


@numba.njit(cache=True, nogil=True)
def _interleave(text, starts, widths, n, patch, spelled, offsets):
    """Lay side by side the rows of blocks written by orjson (``[[a,b],[c,d]]`` each, one
    after the other in ``text``; block ``b``'s first field at ``starts[b]``, ``widths[b]``
    fields a row): fields joined by commas, rows ended by newlines, ``null`` written as an
    empty field, and field ``(i, j)`` replaced by ``spelled[offsets[k]:offsets[k + 1]]``
    where ``k = patch[i, j] >= 0``."""
    out = np.empty(text.size + spelled.size + n, dtype=np.uint8)
    pos = starts.copy()
    o = 0
    for i in range(n):
        col = 0
        for b in range(widths.size):
            q = pos[b]
            for _ in range(widths[b]):
                s = o
                c = text[q]
                while c != _COMMA and c != _CLOSE:
                    out[o] = c
                    o += 1
                    q += 1
                    c = text[q]
                k = patch[i, col]
                if k >= 0:
                    o = s
                    for m in range(offsets[k], offsets[k + 1]):
                        out[o] = spelled[m]
                        o += 1
                elif o - s == 4 and out[s] == _NULL:
                    o = s
                out[o] = _COMMA
                o += 1
                col += 1
                q += 1                          # past the "," or the "]"
            pos[b] = q + 2                      # past ",[" (or "]" and beyond, at the end)
        out[o - 1] = _NEWLINE
    return out[:o]


def _float_text(x):
    return "" if x != x else float.__repr__(x)


# orjson writes the shortest round-trip digits of a float, as repr does, about 20 times
# faster (the store's rows are mostly full-precision metrics: repr was most of its cost). It
# spells some numbers otherwise: non-finite values (null) and those of magnitude in
# [1e-10, 1e-4), which repr writes as "1e-05" or "8.1e-09" (orjson: "0.00001", "8.1e-9").
# Those few take repr, so the bytes are the same with or without orjson (a test compares
# the two on every magnitude); without orjson every float takes repr.
_REPR_BELOW = 1e-4                           # nonzero magnitudes below this: repr's spelling
