"""AMRL vector maps (``NAME.vectormap.txt`` / ``.vectormap.json``): a static map as line segments.

Text: one segment per line, ``x1, y1, x2, y2`` in metres (commas or blanks; blank lines and ``#``
comments skipped). JSON: a list of ``{"p0": {"x": .., "y": ..}, "p1": {"x": .., "y": ..}}``. On load the
map is cleaned as EnML does: collinear segments that overlap or touch are merged, then segments shorter
than 5 cm are dropped. Bad files raise MapFormatError naming the file and line.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, MapFormatError, SourceLocation, brief
from ..located import read_text

MIN_LENGTH = 0.05  # m: shorter segments are dropped on load
COLLINEAR_ANGLE = 0.01  # rad: directions this close count as parallel
COLLINEAR_DIST = 0.01  # m: endpoints this close to the other's line count as on it; also the touching gap
MAX_COORDINATE = 100_000.0  # m: |x|, |y| of any point (a building is far smaller; 1e9 m would be a typo or an attack)
MAX_EXTENT = 5_000.0  # m a map may span on each axis (grids over it must fit in memory)
MAX_MAP_BYTES = 50_000_000  # a vector map file (GDC1, the largest real one here, is 71 kB)


@dataclass
class VectorMap:
    """Line segments (N, 4) as rows x1, y1, x2, y2 in metres."""

    segments: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=float)
        if seg.size == 0:
            seg = np.zeros((0, 4))
        if seg.ndim != 2 or seg.shape[1] != 4:
            raise ValueError(f"VectorMap segments must be (N, 4) rows x1, y1, x2, y2, got shape {seg.shape}")
        self.segments = seg

    def __len__(self) -> int:
        return len(self.segments)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) over every endpoint."""
        s = self.segments
        if not len(s):
            raise ValueError(f"vector map {self.name!r} has no segments, so no bounds")
        return (float(min(s[:, 0].min(), s[:, 2].min())), float(min(s[:, 1].min(), s[:, 3].min())),
                float(max(s[:, 0].max(), s[:, 2].max())), float(max(s[:, 1].max(), s[:, 3].max())))

    def lengths(self) -> np.ndarray:
        s = self.segments
        return np.hypot(s[:, 2] - s[:, 0], s[:, 3] - s[:, 1])


# ------------------------------------------------------------------------------------------------
# EnML clean-up
# ------------------------------------------------------------------------------------------------

def _mergeable_pairs(seg: np.ndarray, angle_tol: float, dist_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j) of segments that are collinear (parallel, each one's endpoints on the other's line) and
    overlap or touch along it. Rows are processed in chunks so memory stays O(N) per row."""
    n = len(seg)
    p, q = seg[:, :2], seg[:, 2:]
    d = q - p
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / length[:, None]
    sin_tol = np.sin(angle_tol)
    out_i, out_j = [], []
    chunk = max(1, 2_000_000 // max(n, 1))
    for start in range(0, n, chunk):
        i = np.arange(start, min(n, start + chunk))
        ui, pi = u[i], p[i]
        par = np.abs(ui[:, None, 0] * u[None, :, 1] - ui[:, None, 1] * u[None, :, 0]) < sin_tol
        par &= np.arange(n)[None, :] > i[:, None]
        # distance of j's endpoints from i's line: |u_i x (x - p_i)|
        base = ui[:, 0] * pi[:, 1] - ui[:, 1] * pi[:, 0]
        off_p = np.abs(ui[:, None, 0] * p[None, :, 1] - ui[:, None, 1] * p[None, :, 0] - base[:, None])
        off_q = np.abs(ui[:, None, 0] * q[None, :, 1] - ui[:, None, 1] * q[None, :, 0] - base[:, None])
        ii, jj = np.nonzero(par & (off_p < dist_tol) & (off_q < dist_tol))
        ii = i[ii]
        # overlap along i's line: j's projected interval meets [0, |i|] (touching within dist_tol)
        rel_p, rel_q = p[jj] - p[ii], q[jj] - p[ii]
        along_p = (u[ii] * rel_p).sum(axis=1)
        along_q = (u[ii] * rel_q).sum(axis=1)
        lo, hi = np.minimum(along_p, along_q), np.maximum(along_p, along_q)
        ok = (lo <= length[ii] + dist_tol) & (hi >= -dist_tol)
        # and i's endpoints on j's line (the relation must hold both ways)
        rel_i = np.stack([p[ii] - p[jj], q[ii] - p[jj]], axis=1)
        off_i = np.abs(u[jj, None, 0] * rel_i[..., 1] - u[jj, None, 1] * rel_i[..., 0])
        ok &= (off_i < dist_tol).all(axis=1)
        out_i.append(ii[ok])
        out_j.append(jj[ok])
    if not out_i:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(out_i), np.concatenate(out_j)


def _merge_groups(seg: np.ndarray, angle_tol: float, dist_tol: float) -> np.ndarray:
    """Group label (lowest member index) of every segment: transitive closure of the mergeable pairs."""
    n = len(seg)
    parent = np.arange(n)

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(*(x.tolist() for x in _mergeable_pairs(seg, angle_tol, dist_tol))):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([find(a) for a in range(n)])


def merge_collinear(segments: np.ndarray, angle_tol: float = COLLINEAR_ANGLE,
                    dist_tol: float = COLLINEAR_DIST) -> np.ndarray:
    """Merge collinear segments that overlap or touch (gap <= dist_tol) into one spanning segment each.

    A merged group keeps the line of its longest member; its extent covers every member's endpoints
    projected on that line. Repeats until nothing merges; order of first appearance is kept.
    """
    seg = np.asarray(segments, dtype=float).reshape(-1, 4)
    seg = seg[np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) > 0]
    while len(seg) > 1:
        label = _merge_groups(seg, angle_tol, dist_tol)
        groups = np.unique(label)
        if len(groups) == len(seg):
            break
        out = []
        for g in groups:  # sorted roots = first member index, so order of appearance is kept
            members = seg[label == g]
            if len(members) == 1:
                out.append(members[0])
                continue
            lens = np.hypot(members[:, 2] - members[:, 0], members[:, 3] - members[:, 1])
            base = members[np.argmax(lens)]
            origin = base[:2]
            u = (base[2:] - base[:2]) / lens.max()
            pts = members.reshape(-1, 2) - origin
            t = pts @ u
            out.append(np.concatenate([origin + t.min() * u, origin + t.max() * u]))
        seg = np.array(out)
    return seg


def clean_segments(segments: np.ndarray, min_length: float = MIN_LENGTH) -> np.ndarray:
    """EnML clean-up: merge overlapping collinear segments, then drop those shorter than ``min_length``."""
    seg = merge_collinear(segments)
    if not len(seg):
        return np.zeros((0, 4))
    return seg[np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) >= min_length]


# ------------------------------------------------------------------------------------------------
# reading
# ------------------------------------------------------------------------------------------------

def _parse_txt(text: str, path: str) -> np.ndarray:
    rows, lines = [], []
    for i, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        parts = body.replace(",", " ").split()
        if len(parts) != 4:
            raise MapFormatError(f"expected 4 columns x1, y1, x2, y2, got {len(parts)}", SourceLocation(path, i))
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise MapFormatError(f"non-numeric field in {brief(body)}", SourceLocation(path, i)) from None
        if not all(np.isfinite(vals)):
            raise MapFormatError(f"non-finite field in {brief(body)}", SourceLocation(path, i))
        if max(abs(v) for v in vals) > MAX_COORDINATE:
            raise MapFormatError(f"a coordinate beyond {MAX_COORDINATE:g} m in {brief(body)}", SourceLocation(path, i))
        rows.append(vals)
        lines.append(i)
    return _bounded(np.array(rows, dtype=float).reshape(-1, 4), path, lines)


def _bounded(segments: np.ndarray, path: str, lines: list[int]) -> np.ndarray:
    """``segments`` when the map fits MAX_EXTENT on each axis (a grid over it can be allocated), else an error at
    the line (``lines[i]``: segment i's) of the segment farthest from the map's median."""
    if len(segments):
        for axis, v in (("x", segments[:, [0, 2]]), ("y", segments[:, [1, 3]])):
            span = float(v.max() - v.min())
            if span > MAX_EXTENT:
                far = int(np.abs(v - np.median(v)).max(axis=1).argmax())
                line = lines[far] if far < len(lines) else 0
                raise MapFormatError(f"the map spans {span:.3g} m in {axis}, more than {MAX_EXTENT:g} m (this "
                                     "segment is the farthest out)", SourceLocation(path, line))
    return segments


def _element_lines(text: str) -> list[int]:
    """1-based line where each element of the top-level JSON array starts."""
    lines, depth, line, in_str, esc = [], 0, 1, False, False
    for ch in text:
        if ch == "\n":
            line += 1
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
            continue
        if ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            if depth == 2:
                lines.append(line)
        elif ch in "]}":
            depth -= 1
    return lines


def _parse_json(text: str, path: str) -> np.ndarray:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise MapFormatError(f"invalid JSON: {e.msg}", SourceLocation(path, e.lineno, e.colno)) from None
    except RecursionError:
        raise MapFormatError("JSON nested too deeply for a vector map", SourceLocation(path, 1)) from None
    if not isinstance(data, list):
        raise MapFormatError('expected a JSON list of {"p0": {x, y}, "p1": {x, y}} segments', SourceLocation(path, 1))
    where = _element_lines(text)
    rows = []
    for i, el in enumerate(data):
        loc = SourceLocation(path, where[i] if i < len(where) else 0)
        if not isinstance(el, dict):
            raise MapFormatError(f"segment {i}: expected an object with p0 and p1, got {brief(el)}", loc)
        vals = []
        for pkey in ("p0", "p1"):
            pt = el.get(pkey)
            if not isinstance(pt, dict):
                raise MapFormatError(f"segment {i}: missing or malformed point", loc, key=pkey)
            for c in ("x", "y"):
                v = pt.get(c)
                if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
                    raise MapFormatError(f"segment {i}: expected a finite number, got {brief(v)}", loc,
                                         key=f"{pkey}.{c}")
                if abs(v) > MAX_COORDINATE:
                    raise MapFormatError(f"segment {i}: a coordinate beyond {MAX_COORDINATE:g} m", loc,
                                         key=f"{pkey}.{c}")
                vals.append(float(v))
        rows.append(vals)
    return _bounded(np.array(rows, dtype=float).reshape(-1, 4), path, where)


def read_segments(path: str | Path) -> np.ndarray:
    """Raw segments of a .txt or .json vector map, without clean-up."""
    path = Path(path)
    try:
        text = read_text(path, limit=MAX_MAP_BYTES, what="vector map")
    except InputError as e:
        raise MapFormatError(e.message, e.location) from None
    is_json = path.suffix.lower() == ".json" or text.lstrip().startswith("[")
    return _parse_json(text, str(path)) if is_json else _parse_txt(text, str(path))


def map_name(path: str | Path) -> str:
    """``GDC1`` for ``.../GDC1.vectormap.txt``."""
    return Path(path).name.split(".")[0]


def load_vectormap(path: str | Path, clean: bool = True) -> VectorMap:
    """Read an AMRL vector map (.txt or .json); ``clean`` applies the EnML clean-up."""
    seg = read_segments(path)
    if clean:
        seg = clean_segments(seg)
    return VectorMap(seg, map_name(path))


# ------------------------------------------------------------------------------------------------
# writing
# ------------------------------------------------------------------------------------------------

def save_vectormap(vmap: VectorMap, path: str | Path) -> Path:
    """Write as text (``x1, y1, x2, y2`` lines) or, for a .json path, AMRL's JSON; values round-trip exactly."""
    path = Path(path)
    seg = np.asarray(vmap.segments, dtype=float).reshape(-1, 4)
    if path.suffix.lower() == ".json":
        items = [f'{{"p0":{{"x":{float(a)!r}, "y":{float(b)!r}}}, "p1":{{"x":{float(c)!r}, "y":{float(d)!r}}}}}'
                 for a, b, c, d in seg]
        path.write_text("[\n" + ",\n".join(items) + "\n]\n")
    else:
        path.write_text("".join(", ".join(repr(float(v)) for v in row) + "\n" for row in seg))
    return path
