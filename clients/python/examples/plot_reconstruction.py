#!/usr/bin/env python3
"""Plots original vs. reconstructed trajectories of a stored motion to PNG.

Like the paper's figures: for a few joints, x/y/z over time of the recorded
motion (solid) and of the centralized-network reconstruction the server
stores (dashed), segment boundaries as vertical lines; and an extension
(dotted): the server's generator fitted on the first --extend-from of the
frames (default 0.6) and continued for --extend-seconds (default 1), drawn
against what was recorded after that point.

    python3 clients/python/examples/plot_reconstruction.py \
        --server 127.0.0.1:50051 --motion 16_09 \
        --original ../shared/data/cmu_asfamc_terryum/16_09.amc --out 16_09.png

--original is the recorded file: a position CSV (`motiondb convert FILE
--out F.csv`) is read directly; any other motion file is converted with the
`motiondb` CLI (--motiondb, else $MOTIONDB_CLI, else `motiondb` on PATH).
Without --original only the reconstruction is drawn. Needs the stubs on
PYTHONPATH (BUILD_DIR/python) and clients/python for the package.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import motiondb  # noqa: E402


def original_positions(path, cli):
    """(names, frames, positions) of the recorded motion."""
    if path.lower().endswith(".csv"):
        try:
            return motiondb.read_position_csv(path)
        except ValueError:
            pass  # a marker table, not a position CSV: let the CLI read it
    cli = cli or os.environ.get("MOTIONDB_CLI") or shutil.which("motiondb")
    if not cli:
        sys.exit("plot_reconstruction: no motiondb CLI to read %s (pass --motiondb)" % path)
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "original.csv")
        r = subprocess.run([cli, "convert", path, "--out", out], capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit("plot_reconstruction: %s" % r.stderr.strip())
        return motiondb.read_position_csv(out)


def default_points(info, names):
    """One distal point of each limb plus the head, when the body parts say so."""
    parts = {p: list(info.body_parts[p].names) for p in info.body_parts}
    chosen = []
    for part, pick in (("left_leg", -1), ("right_arm", -1), ("head", -1)):
        if parts.get(part):
            chosen.append(parts[part][pick])
    return [p for p in chosen if p in names] or names[:3]


def print_extension_errors(original, ext, cut):
    """MPJPE of the extension against the recording over 0.5 s and 1 s past `cut`."""
    names = [n for n in ext.point_names if n in original]
    recorded = np.stack([original[n] for n in names], axis=1)
    for horizon in (0.5, 1.0):
        end = min(cut + int(round(horizon * ext.fps)), ext.frames, recorded.shape[0])
        if end <= cut:
            continue
        err = motiondb.mpjpe_mm(recorded[cut:end],
                                np.stack([ext.point(n)[cut:end] for n in names], axis=1))
        print("extension from frame %d: MPJPE over the next %.1f s %.1f mm" % (cut, horizon, err))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--server", default=os.environ.get("MOTIONDB_SERVER", "127.0.0.1:50051"))
    ap.add_argument("--token", default=os.environ.get("MOTIONDB_TOKEN"))
    ap.add_argument("--motion", required=True, help="stored motion name")
    ap.add_argument("--original", help="the recorded file (position CSV or any motion file)")
    ap.add_argument("--motiondb", help="motiondb CLI used to read --original")
    ap.add_argument("--points", help="comma-separated joints/markers (default: feet, hand, head)")
    ap.add_argument("--out", default=None, help="PNG path (default NAME.png)")
    ap.add_argument("--extend-from", type=float, default=0.6,
                    help="fraction of the frames the extension is fitted on (0 = no extension)")
    ap.add_argument("--extend-seconds", type=float, default=1.0,
                    help="seconds the extension continues past that point")
    args = ap.parse_args()
    if not 0 <= args.extend_from < 1:
        sys.exit("plot_reconstruction: --extend-from must be in [0, 1)")

    with motiondb.Client(args.server, token=args.token) as db:
        try:
            info = db.get(args.motion)
            rec = db.reconstruct(args.motion)
            ext, cut = None, 0
            if args.extend_from > 0:
                cut = int(round(args.extend_from * info.frames))
                ext = db.extend(args.motion, args.extend_seconds, from_frame=cut)
        except motiondb.MotionDbError as err:
            sys.exit("plot_reconstruction: %s" % err)
    points = args.points.split(",") if args.points else default_points(info, rec.point_names)
    for p in points:
        if p not in rec.point_names:
            sys.exit("plot_reconstruction: motion %s has no point %r" % (args.motion, p))

    original = None
    if args.original:
        names, frames, pos = original_positions(args.original, args.motiondb)
        if pos.shape[0] != rec.frames:
            sys.exit("plot_reconstruction: %s has %d frames, the stored motion %d"
                     % (args.original, pos.shape[0], rec.frames))
        original = {n: pos[:, i, :] for i, n in enumerate(names)}

    t = rec.times()
    fig, axes = plt.subplots(len(points), 3, figsize=(12, 2.6 * len(points)),
                             sharex=True, squeeze=False)
    for row, p in enumerate(points):
        r = rec.point(p)
        for col, axis in enumerate("xyz"):
            ax = axes[row][col]
            if original is not None and p in original:
                ax.plot(t, original[p][:, col], "k-", lw=1.2, label="recorded")
            ax.plot(t, r[:, col], "r--", lw=1.0, label="network")
            if ext is not None:
                ahead = slice(cut, ext.frames)
                ax.plot(ext.times()[ahead], ext.point(p)[ahead, col], "b:", lw=1.4,
                        label="extension")
                ax.axvline(cut / rec.fps, color="b", lw=0.6)
            for seg in info.segments[1:]:
                ax.axvline(seg.start / rec.fps, color="0.6", lw=0.6)
            ax.set_title("%s %s (mm)" % (p, axis), fontsize=9)
            if row == len(points) - 1:
                ax.set_xlabel("time (s)")
    axes[0][0].legend(fontsize=8, loc="best")
    fig.suptitle("%s: %d frames at %g fps, %d segment(s), %s basis, MPJPE %.1f mm"
                 % (info.name, info.frames, info.fps, len(info.segments), info.basis,
                    info.mpjpe_mm))
    fig.tight_layout()
    out = args.out or args.motion + ".png"
    fig.savefig(out, dpi=110)
    if ext is not None and original is not None:
        print_extension_errors(original, ext, cut)
    if original is not None:
        both = [n for n in rec.point_names if n in original]
        err = motiondb.mpjpe_mm(np.stack([original[n] for n in both], axis=1),
                                np.stack([rec.point(n) for n in both], axis=1))
        print("wrote %s (MPJPE recomputed from the recording: %.2f mm; server: %.2f mm)"
              % (out, err, info.mpjpe_mm))
    else:
        print("wrote %s" % out)


if __name__ == "__main__":
    main()
