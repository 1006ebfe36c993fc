#!/usr/bin/env python3
"""How extend's body-extrapolation time constants were chosen.

A numpy copy of BodyBranch (core/model/generator.cc): the root (trunk
centroid) glides on at its horizontal end velocity, decaying with ROOT, and
its height relaxes towards its mean height with RELAX; the pose relative to
it moves on at its end velocity, decaying with POSE, and relaxes towards the
clip's mean relative pose with RELAX. Every grid point
is scored on extend_bench's clips and split (first 60 % given, MPJPE over the
next 0.5 s + 1 s). Prints the best on all clips, the best on each half (even
or odd position in extend_bench's order) scored on the other half, and the
leave-one-out mean (each clip scored with the constants best on the rest)
and the mean when each clip takes the grid point best on its own last three
1 s windows of the given part.
Then, at extend's constants (CHOSEN), two variants (the centroid of every
point as the root; the root's vertical velocity kept instead of its
height relaxing) and the error split by subject and
horizon: the extrapolation as it is, with the recorded root (its pose error
alone) and with the recorded relative pose (its root error alone), beside
the same three for holding the last pose.

Usage: MOTIONDB_DATA=/work/shared/data bench/extend_tune.py [build/motiondb]
"""
import csv
import itertools
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

OBSERVED = 0.6
VELOCITY_SECONDS = 0.05
ROOT = (0.2, 0.3, 0.5, 1.0)
POSE = (0.0, 0.05, 0.1, 0.2)
RELAX = (0.25, 0.5, 1.0, 2.0, np.inf)
CHOSEN = (0.5, 0.1, 0.5)  # kRootGlide, kPoseGlide, kPoseRelax


def clips(data):
    paths = [f"{data}/cmu_bvh_bvh11_131/{f}.bvh" for f in ("131_01", "131_02", "131_03")]
    with open(f"{data}/catalog.csv") as f:
        for r in csv.DictReader(f):
            if r["source"] == "cmu_asfamc_terryum" and r["format"] == "amc":
                paths.append(f"{data}/{r['path']}")
    return paths


def load(motiondb, path, tmp):
    info = json.loads(subprocess.run([motiondb, "inspect", path, "--json"], check=True,
                                     capture_output=True, text=True).stdout)
    out = os.path.join(tmp, "m.csv")
    subprocess.run([motiondb, "convert", path, "--out", out], check=True, capture_output=True)
    a = np.genfromtxt(out, delimiter=",", skip_header=1)
    names = info["markers"]
    parts = info["body_parts"]
    index = lambda part: [names.index(p) for p in parts.get(part, [])]
    return a[:, 2:], info["fps"], index("trunk"), index("left_leg") + index("right_leg")


def centroid(x, points):
    return np.nanmean(x.reshape(len(x), -1, 3)[:, points, :], axis=1)


def slope(y, fps):
    t = np.arange(len(y)) / fps
    t = t - t.mean()
    return np.nansum(t[:, None] * (y - np.nanmean(y, 0)), 0) / np.sum(t * t)


def reach(s, tau):
    if tau <= 0:
        return np.zeros_like(s)
    return tau * (1 - np.exp(-s / tau))


class Body:
    """The body extrapolation's end state of a given part x (frames x 3P)."""

    def __init__(self, x, fps, trunk, legs, all_points=False, vertical=False):
        points = x.shape[1] // 3
        if all_points or not trunk:
            trunk = list(range(points))
        root = centroid(x, trunk)
        up = np.array([0.0, 1.0, 0.0])
        if legs:
            axis = np.nanmean(root - centroid(x, legs), 0)
            up = axis / np.linalg.norm(axis)
        last = max(3, int(round(VELOCITY_SECONDS * fps)))
        v = slope(root[-last:], fps)
        self.root_v = v if vertical else v - v.dot(up) * up
        self.root = root[-1]
        self.up, self.height = up, np.nanmean(root @ up)
        self.settle = not vertical
        self.trunk = trunk
        rel = x - np.tile(root, (1, points))
        self.rel = rel[-1]
        self.rel_v = slope(rel[-last:], fps)
        self.mean = np.nanmean(rel, 0)
        self.points, self.fps = points, fps

    def predict(self, rows, root_tau, pose_tau, relax_tau):
        s = np.arange(1, rows + 1) / self.fps
        root = self.root + np.outer(reach(s, root_tau), self.root_v)
        if self.settle:
            drop = (self.height - self.root @ self.up) * (1 - np.exp(-s / relax_tau))
            root = root + np.outer(drop, self.up)
        moved = self.rel + np.outer(reach(s, pose_tau), self.rel_v)
        keep = np.exp(-s / relax_tau)[:, None]
        return np.tile(root, (1, self.points)) + self.mean + (moved - self.mean) * keep


def split(body, truth, pred):
    """pred with the recorded root, and with the recorded relative pose."""
    tiled = lambda c: np.tile(c, (1, body.points))
    root_true, root_pred = centroid(truth, body.trunk), centroid(pred, body.trunk)
    return (pred - tiled(root_pred) + tiled(root_true),
            truth - tiled(root_true) + tiled(root_pred))


def mpjpe(truth, pred):
    return np.nanmean(np.linalg.norm((truth - pred).reshape(len(truth), -1, 3), axis=2))


def backtest_choice(x, fps, trunk, legs, grid, windows=3):
    """Index of the grid point best over the last `windows` 1 s windows of
    the given part x (half a window apart), each predicted from before it."""
    rows = int(round(fps))
    total = np.zeros(len(grid))
    for k in range(windows):
        end = len(x) - rows - k * (rows // 2)
        if end < rows:
            break
        body, truth = Body(x[:end], fps, trunk, legs), x[end:end + rows]
        for i, g in enumerate(grid):
            p = body.predict(rows, *g)
            total[i] += mpjpe(truth[:rows // 2], p[:rows // 2]) + mpjpe(truth, p)
    return int(np.argmin(total))


def main():
    motiondb = sys.argv[1] if len(sys.argv) > 1 else "build/motiondb"
    grid = list(itertools.product(ROOT, POSE, RELAX))
    scores = []  # clips x grid x 2 horizons
    picked = []  # clips x 2: the grid point best on the clip's own backtest windows
    variants = []  # clips x [every point's centroid as root, vertical velocity kept] x 2
    why = {}  # subject -> rows of [as is, recorded root, recorded pose] x 2 horizons
    with tempfile.TemporaryDirectory() as tmp:
        for path in clips(os.environ.get("MOTIONDB_DATA", "/work/shared/data")):
            x, fps, trunk, legs = load(motiondb, path, tmp)
            n, rows = int(np.floor(OBSERVED * len(x) + 0.5)), int(round(fps))
            if n < 16 or n + rows > len(x):
                continue
            body, truth = Body(x[:n], fps, trunk, legs), x[n:n + rows]
            row = []
            for g in grid:
                p = body.predict(rows, *g)
                row.append([mpjpe(truth[:rows // 2], p[:rows // 2]), mpjpe(truth, p)])
            scores.append(row)
            picked.append(row[backtest_choice(x[:n], fps, trunk, legs, grid)])
            v = []
            for options in ({"all_points": True}, {"vertical": True}):
                q = Body(x[:n], fps, trunk, legs, **options).predict(rows, *CHOSEN)
                v.append([mpjpe(truth[:rows // 2], q[:rows // 2]), mpjpe(truth, q)])
            variants.append(v)
            p = body.predict(rows, *CHOSEN)
            hold = np.repeat(x[n - 1:n], rows, axis=0)
            e = []
            for h in (rows // 2, rows):
                for q in (p,) + split(body, truth, p) + (hold,) + split(body, truth, hold):
                    e.append(mpjpe(truth[:h], q[:h]))
            subject = os.path.basename(path).split("_")[0]
            why.setdefault(subject, []).append(e)
    scores = np.array(scores)
    total = scores.sum(axis=2)
    clip = np.arange(len(scores))
    show = lambda g: "root %.2f pose %.2f relax %.2f" % g
    best = int(np.argmin(total.mean(0)))
    print("%d clips; best on all: %s: %.1f | %.1f mm" % ((len(scores), show(grid[best])) +
                                                         tuple(scores[:, best].mean(0))))
    for name, train in (("even", clip % 2 == 0), ("odd", clip % 2 == 1)):
        g = int(np.argmin(total[train].mean(0)))
        print("best on the %s half: %s: own %.1f | %.1f, other half %.1f | %.1f mm" %
              ((name, show(grid[g])) + tuple(scores[train, g].mean(0)) +
               tuple(scores[~train, g].mean(0))))
    loo = [scores[i, int(np.argmin(np.delete(total, i, 0).mean(0)))] for i in clip]
    print("leave-one-out: %.1f | %.1f mm" % tuple(np.mean(loo, 0)))
    print("per clip, the grid point best on its own last 3 windows: %.1f | %.1f mm" %
          tuple(np.mean(picked, 0)))
    v = np.mean(variants, 0)
    print("at %s: root = every point's centroid %.1f | %.1f; root's vertical velocity"
          " kept, its height not relaxed %.1f | %.1f mm" % ((show(CHOSEN),) + tuple(v[0]) + tuple(v[1])))
    print("\nat %s, MPJPE (mm) over 0.5 s, then 1 s: extend as is, with the recorded"
          " root, with the recorded pose; hold the same" % show(CHOSEN))
    rows_all = []
    for subject, rows in sorted(why.items()):
        rows_all += rows
        print("subject %-4s %2d clips" % (subject, len(rows)) +
              " %6.1f" * 12 % tuple(np.mean(rows, 0)))
    print("all          %2d clips" % len(rows_all) + " %6.1f" * 12 % tuple(np.mean(rows_all, 0)))


if __name__ == "__main__":
    main()
