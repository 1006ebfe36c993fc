"""Reading the CONTRACT position CSV (frame,time_s,NAME_x,NAME_y,NAME_z,...)."""
import csv
from typing import List, Tuple

import numpy as np


def read_position_csv(path: str) -> Tuple[List[str], np.ndarray, np.ndarray]:
    """(point names, frame numbers, positions frames x points x 3 in mm).
    Empty cells (missing samples) are NaN."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0][:2] != ["frame", "time_s"] or (len(rows[0]) - 2) % 3 != 0:
        raise ValueError("%s: not a position CSV (header must be frame,time_s,NAME_x,...)" % path)
    header = rows[0]
    names = []
    for i in range(2, len(header), 3):
        name = header[i][:-2]
        if header[i:i + 3] != [name + "_x", name + "_y", name + "_z"]:
            raise ValueError("%s: column %d: expected %s_x,%s_y,%s_z" % (path, i + 1, name, name, name))
        names.append(name)
    frames = np.empty(len(rows) - 1, dtype=np.int64)
    values = np.full((len(rows) - 1, len(header) - 2), np.nan)
    for r, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise ValueError("%s:%d: %d cells, header has %d" % (path, r + 2, len(row), len(header)))
        frames[r] = int(row[0])
        for c, cell in enumerate(row[2:]):
            if cell != "":
                values[r, c] = float(cell)
    return names, frames, values.reshape(len(rows) - 1, len(names), 3)


def mpjpe_mm(original: np.ndarray, reconstructed: np.ndarray) -> float:
    """Mean over frames and points with data of the Euclidean distance (mm),
    as CONTRACT.md defines mpjpe_mm. Both are frames x points x 3."""
    d = np.linalg.norm(original - reconstructed, axis=2)
    return float(np.nanmean(d))
