#!/usr/bin/env python3
"""The Python client (clients/python/motiondb) against the real motiondb-server.

Run by ctest (python_client_test) with MOTIONDB_BINARY_DIR and PYTHONPATH
(BUILD_DIR/python for the generated stubs, clients/python for the package).
Ingests the CMU ASF/AMC set listed in the shared data's catalog.csv, queries
with and without weights, reconstructs and compares with the recording,
uploads positions, deletes, restarts the server and finds everything still
there, and draws the example figure. Exit 77 (skipped) when the data is
missing, unless CI=true.
"""
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
import motiondb  # noqa: E402  (the package pip installed; see CMakeLists.txt)

if os.path.realpath(motiondb.__file__).startswith(
        os.path.realpath(os.path.join(SOURCE, "clients")) + os.sep):
    sys.exit("python_client_test: motiondb came from the source tree, not the "
             "installed package: %s" % motiondb.__file__)

BIN = os.environ.get("MOTIONDB_BINARY_DIR", os.path.join(SOURCE, "build"))
DATA = os.environ.get("MOTIONDB_DATA") or os.path.join(SOURCE, "..", "shared", "data")


def cmu_amc_folders():
    """Folder -> number of .amc clips, from catalog.csv (source cmu_*, format amc)."""
    folders = {}
    with open(os.path.join(DATA, "catalog.csv"), newline="") as f:
        for row in csv.DictReader(f):
            if row["format"] == "amc" and row["source"].startswith("cmu_"):
                d = os.path.join(DATA, os.path.dirname(row["path"]))
                folders[d] = folders.get(d, 0) + 1
    return folders


class Server:
    """motiondb-server on a free loopback port over `db`."""

    def __init__(self, db, log_dir):
        self.out = open(os.path.join(log_dir, "server.out"), "w+")
        self.err = open(os.path.join(log_dir, "server.err"), "w+")
        self.proc = subprocess.Popen(
            [os.path.join(BIN, "motiondb-server"), "--db", db, "--listen", "127.0.0.1:0"],
            stdout=self.out, stderr=self.err)
        deadline = time.time() + 30
        while time.time() < deadline:
            self.out.seek(0)
            text = self.out.read()
            if "listening on " in text and text.endswith("\n"):
                self.address = text.split("listening on ", 1)[1].split()[0]
                return
            if self.proc.poll() is not None:
                self.err.seek(0)
                raise RuntimeError("server exited: " + self.err.read())
            time.sleep(0.01)
        raise RuntimeError("server printed no 'listening on' line")

    def stop(self):
        self.proc.terminate()
        code = self.proc.wait(timeout=30)
        self.out.close()
        self.err.close()
        return code


class PythonClientTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="motiondb-py-test")
        self.db = os.path.join(self.tmp, "db.sqlite")
        self.server = Server(self.db, self.tmp)

    def tearDown(self):
        if self.server is not None:
            self.server.stop()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def check_hits(self, hits, query, weights):
        prev = -1.0
        for h in hits:
            self.assertNotEqual(h.motion, query)
            self.assertGreaterEqual(h.distance, prev)
            prev = h.distance
            self.assertEqual(set(h.part_distances), set(motiondb.BODY_PARTS))
            total = sum(weights.get(p, 1.0) * d for p, d in h.part_distances.items())
            self.assertAlmostEqual(h.distance, total, delta=1e-9 * max(1.0, total))
            # The matched span, in frames and seconds of one frame rate.
            self.assertLess(h.start, h.end)
            self.assertGreaterEqual(h.start, 0)
            self.assertAlmostEqual(h.start_s * (h.end - h.start), h.start * (h.end_s - h.start_s),
                                   delta=1e-6 * h.end)
        spans = {}
        for h in hits:
            for s, e in spans.get(h.motion, []):
                self.assertFalse(h.start < e and s < h.end, "overlapping hits of %s" % h.motion)
            spans.setdefault(h.motion, []).append((h.start, h.end))
        return {(h.motion, h.start, h.end): h for h in hits}

    def test_cmu_asf_amc_set_end_to_end(self):
        folders = cmu_amc_folders()
        self.assertTrue(folders, "catalog.csv lists no CMU AMC clips")
        clips = sum(folders.values())
        db = motiondb.Client(self.server.address)

        results = []
        for folder in sorted(folders):
            results += db.ingest_dir(folder, jobs=2, label="cmu")
        failed = [r for r in results if r.status == "failed"]
        self.assertEqual(failed, [])
        self.assertEqual(len(results), clips)
        self.assertTrue(all(r.status == "ingested" and r.frames > 0 for r in results))
        by_name = {r.motion: r for r in results}
        # Hashes: the client's content_hash is the server's (asf + amc bytes),
        # and resume skips without uploading.
        first = min(results, key=lambda r: os.path.getsize(r.path))
        with open(first.path, "rb") as f:
            amc = f.read()
        with open(motiondb.find_asf(first.path), "rb") as f:
            asf = f.read()
        info = db.get(first.motion)
        self.assertEqual(info.content_hash, motiondb.content_hash(asf + amc))
        self.assertEqual(db.find_content([info.content_hash, "0" * 16]), [first.motion, ""])
        again = db.ingest_file(first.path, resume=True)
        self.assertEqual((again.status, again.uploaded, again.motion),
                         ("skipped", False, first.motion))
        again = db.ingest_file(first.path)
        self.assertEqual((again.status, again.uploaded), ("skipped", True))

        listed = db.list()
        self.assertEqual(len(listed), clips)
        self.assertEqual({m.label for m in listed}, {"cmu"})
        # Small pages read the same motions in the same (name) order.
        paged = db.list(page_size=7)
        self.assertEqual([m.name for m in paged], [m.name for m in listed])
        self.assertEqual([m.name for m in listed], sorted(m.name for m in listed))
        self.assertEqual(db.stats()["motions"], clips)

        # Queries with and without weights.
        q = first.motion
        plain = self.check_hits(db.query(motion=q, k=1000), q, {})
        self.assertEqual(len({key[0] for key in plain}), clips - 1)
        weights = {"left_leg": 2.0, "right_leg": 2.0, "head": 0.0}
        weighted = self.check_hits(db.query(motion=q, k=1000, weights=weights), q, weights)
        # Other weights may make another window of a motion its nearest; the
        # windows in both answers have the same part distances.
        shared = set(weighted) & set(plain)
        self.assertGreaterEqual(2 * len(shared), len(weighted))
        self.assertTrue(any(weighted[k].distance != plain[k].distance for k in shared))
        for key in shared:
            for part, d in plain[key].part_distances.items():
                self.assertAlmostEqual(weighted[key].part_distances[part], d, delta=1e-9 * max(1, d))
        top = db.query(motion=q, k=3)
        self.assertEqual(len(top), 3)
        # A batch answers each entry as query() would; a bad entry gets its
        # own error and the rest still run.
        batch = db.query_batch([{"motion": q, "k": 3}, {"motion": "no_such"},
                                {"motion": q, "k": 1000, "weights": weights}])
        self.assertEqual(len(batch), 3)
        self.assertEqual(batch[0], top)
        self.assertIsInstance(batch[1], motiondb.MotionDbError)
        self.assertEqual(batch[1].code.name, "NOT_FOUND")
        self.assertEqual({(h.motion, h.start, h.end) for h in batch[2]}, set(weighted))
        # mirror=True on a raw vector: the vector and its left/right swap
        # find the same moments, each matched the other way round.
        vec = [0.25 * ((7 * i) % 5) - 0.4 for i in range(18)]
        swapped = vec[0:6] + vec[9:12] + vec[6:9] + vec[15:18] + vec[12:15]
        a = db.query(features=vec, k=5, mirror=True)
        b = db.query(features=swapped, k=5, mirror=True)
        self.assertEqual([(h.motion, h.start, h.end, h.distance) for h in a],
                         [(h.motion, h.start, h.end, h.distance) for h in b])
        self.assertEqual([h.mirrored for h in a], [not h.mirrored for h in b])
        self.assertFalse(any(h.mirrored for h in db.query(features=vec, k=5)))
        both = db.query(features=vec, k=5, mirror=True, tempo_invariant=True)
        self.assertEqual(db.query_batch([{"features": vec, "k": 5, "mirror": True,
                                          "tempo_invariant": True}])[0], both)
        with self.assertRaises(motiondb.MotionDbError) as err:
            db.query(motion=q, weights={"tail": 1})
        self.assertEqual(err.exception.code.name, "INVALID_ARGUMENT")
        self.assertIn("tail", err.exception.message)

        # Reconstruct to numpy and CSV; the server's MPJPE matches the one
        # recomputed against the recording (converted by the CLI).
        rec = db.reconstruct(q)
        self.assertEqual(rec.positions.shape, (info.frames, len(info.point_names), 3))
        csv_path = os.path.join(self.tmp, "rec.csv")
        rec.to_csv(csv_path)
        names, frames, from_csv = motiondb.read_position_csv(csv_path)
        self.assertEqual(names, list(info.point_names))
        np.testing.assert_allclose(from_csv, rec.positions, atol=1e-3)
        orig_csv = os.path.join(self.tmp, "orig.csv")
        subprocess.run([os.path.join(BIN, "motiondb"), "convert", first.path, "--out", orig_csv],
                       check=True, capture_output=True)
        onames, _, orig = motiondb.read_position_csv(orig_csv)
        self.assertEqual(onames, names)
        recomputed = motiondb.mpjpe_mm(orig, from_csv)
        print("mpjpe %s: server %.4f mm, recomputed %.4f mm" % (q, info.mpjpe_mm, recomputed))
        self.assertGreater(info.mpjpe_mm, 0)
        self.assertAlmostEqual(recomputed, info.mpjpe_mm, delta=0.01 * info.mpjpe_mm + 0.01)
        self.assertAlmostEqual(by_name[q].mpjpe_mm, info.mpjpe_mm)
        seg = db.reconstruct(q, segment=0)
        self.assertEqual(seg.first_frame, info.segments[0].start)
        np.testing.assert_array_equal(seg.positions, rec.positions[:seg.frames])

        # Re-segmenting from the kept recording: one segment, then again (no
        # change), then back to automatic.
        self.assertEqual(info.segmentation, "auto")
        self.assertTrue(info.has_source)
        one = db.resegment(motion=q, fit={"segments": "none"})
        self.assertEqual([(r.status, r.segments) for r in one], [("resegmented", 1)])
        self.assertEqual(db.get(q).segmentation, "none")
        again = db.resegment(motion=q, fit={"segments": "none"})
        self.assertEqual(again[0].status, "unchanged")
        back = db.resegment(motion=q)
        self.assertEqual(back[0].status, "resegmented")
        self.assertEqual(len(db.get(q).segments), len(info.segments))
        with self.assertRaises(motiondb.MotionDbError) as err:
            db.resegment(motion="no_such_motion")
        self.assertEqual(err.exception.code.name, "NOT_FOUND")

        # Positions upload: the recording as frames (float32), no file.
        orig[5, 2, :] = np.nan  # one missing sample
        up = db.ingest_positions(q + "_frames", names, orig, info.fps, label="frames")
        self.assertEqual((up.status, up.frames), ("ingested", info.frames))
        stored = db.get(q + "_frames")
        self.assertEqual(stored.source_format, "frames")
        self.assertAlmostEqual(stored.mpjpe_mm, info.mpjpe_mm, delta=0.1 * info.mpjpe_mm + 0.1)
        bad = orig.copy()
        bad[7, 1, 0] = np.inf
        with self.assertRaises(motiondb.MotionDbError) as err:
            db.ingest_positions("bad", names, bad, info.fps)
        self.assertEqual(err.exception.code.name, "INVALID_ARGUMENT")
        self.assertIn("frame 7, point '%s'" % names[1], err.exception.message)

        # Fill: a planted gap comes back filled, recorded samples as sent.
        holed = orig.copy()
        holed[40:70, 3, :] = np.nan
        filled = db.fill_positions(names, holed, info.fps)
        self.assertEqual(filled.filled_samples, 31)  # the gap and frame 5's sample
        self.assertEqual(filled.gaps, 2)
        self.assertTrue(filled.filled[40:70, 3].all())
        self.assertEqual(int(filled.filled.sum()), 31)
        kept = ~np.isnan(holed)
        np.testing.assert_array_equal(filled.positions[kept],
                                      holed.astype(np.float32).astype(np.float64)[kept])
        self.assertLess(motiondb.mpjpe_mm(orig[40:70, 3:4], filled.positions[40:70, 3:4]), 60.0)
        self.assertEqual(len(db.list()), clips + 1)  # nothing was stored by fill

        # Extend and generate from the kept recording.
        ext = db.extend(q, 1.0)
        self.assertEqual(ext.frames, info.frames + int(round(info.fps)))
        self.assertEqual((ext.point_names, ext.first_frame), (list(info.point_names), 0))
        cut = int(0.6 * info.frames)
        early = db.extend(q, 0.5, from_frame=cut)
        self.assertEqual(early.frames, cut + int(round(0.5 * info.fps)))
        # The fitted frames meet the recording where the continuation starts.
        self.assertLess(motiondb.mpjpe_mm(orig[cut - 1:cut], early.positions[cut - 1:cut]), 20.0)
        gen = db.generate(q, tempo=2.0, seconds=3.0)
        self.assertEqual(gen.frames, int(round(3.0 * info.fps)))
        self.assertEqual([p.motion for p in gen.parts], [q])
        np.testing.assert_allclose(gen.parts[0].frequencies_hz,
                                   [2 * f for f in gen.parts[0].stored_frequencies_hz])
        self.assertTrue(np.isfinite(gen.positions).all())
        other_motion = sorted(n for n in by_name if n != q)[0]
        seq = db.generate(q, seconds=4.0, then=[other_motion], transition=1.0)
        self.assertEqual([p.motion for p in seq.parts], [q, other_motion])
        self.assertEqual(seq.parts[0].end_frame, seq.parts[1].first_frame)
        self.assertLess(seq.parts[0].switch_start, seq.parts[0].switch_end)
        for call, code in ((lambda: db.generate(q, tempo=5.0), "INVALID_ARGUMENT"),
                           (lambda: db.generate(q, seconds=0.0), "INVALID_ARGUMENT"),
                           (lambda: db.generate("no_such_motion"), "NOT_FOUND"),
                           (lambda: db.generate(q, segment=999), "NOT_FOUND"),
                           (lambda: db.extend(q, -1.0), "INVALID_ARGUMENT"),
                           (lambda: db.extend(q, 1.0, from_frame=info.frames + 1),
                            "INVALID_ARGUMENT"),
                           (lambda: db.extend("no_such_motion", 1.0), "NOT_FOUND")):
            with self.assertRaises(motiondb.MotionDbError) as err:
                call()
            self.assertEqual(err.exception.code.name, code, err.exception.message)

        # The example figure.
        png = os.path.join(self.tmp, "fig.png")
        out = subprocess.run(
            [sys.executable, os.path.join(SOURCE, "clients", "python", "examples",
                                          "plot_reconstruction.py"),
             "--server", self.server.address, "--motion", q, "--original", first.path,
             "--motiondb", os.path.join(BIN, "motiondb"), "--out", png],
            capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertIn("MPJPE recomputed", out.stdout)
        self.assertIn("extension from frame", out.stdout)
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertGreater(os.path.getsize(png), 20000)

        # Delete, restart on the same database: everything else is there.
        self.assertTrue(db.delete(q))
        with self.assertRaises(motiondb.MotionDbError) as err:
            db.delete(q)
        self.assertEqual(err.exception.code.name, "NOT_FOUND")
        other = sorted(n for n in by_name if n != q)[0]
        before = db.reconstruct(other).positions
        db.close()
        self.assertEqual(self.server.stop(), 0)
        self.server = Server(self.db, self.tmp)
        with motiondb.Client(self.server.address) as db2:
            names_after = {m.name for m in db2.list()}
            self.assertEqual(names_after, (set(by_name) - {q}) | {q + "_frames"})
            st = db2.stats()
            self.assertEqual((st["motions"], st["integrity"]), (clips, "ok"))
            np.testing.assert_array_equal(db2.reconstruct(other).positions, before)
            self.check_hits(db2.query(motion=other, k=1000), other, {})
            with self.assertRaises(motiondb.MotionDbError) as err:
                db2.get(q)
            self.assertEqual(err.exception.code.name, "NOT_FOUND")


    def test_ingest_dir_names_by_path(self):
        # HDM05 ships one take as .amc and .c3d: by stem the second collides,
        # by path each keeps its extension; nested folders name by path.
        folder = os.path.join(DATA, "hdm05_parser_sample")
        fast = {"oscillators": 2, "satellites": 40, "segments": "none"}
        with motiondb.Client(self.server.address) as db:
            stem = db.ingest_dir(folder, fit=fast)
            self.assertEqual(sorted(r.status for r in stem), ["failed", "ingested"])
            self.assertIn("ALREADY_EXISTS", [r for r in stem if r.status == "failed"][0].error)
            db.delete(stem[0].motion if stem[0].status == "ingested" else stem[1].motion)
            by_path = db.ingest_dir(folder, fit=fast, names="path")
            self.assertEqual(sorted((r.motion, r.status) for r in by_path),
                             [("HDM_dg_06-03_03_120.amc", "ingested"),
                              ("HDM_dg_06-03_03_120.c3d", "ingested")])
            nested = os.path.join(self.tmp, "takes", "sub", "dir")
            os.makedirs(nested)
            shutil.copy(os.path.join(folder, "HDM_dg_06-03_03_120.c3d"),
                        os.path.join(nested, "clip.c3d"))
            got = db.ingest_dir(os.path.join(self.tmp, "takes"), fit=fast, names="path")
            # Same content as the stored .c3d: a skip under the stored name.
            self.assertEqual([(r.status, r.motion) for r in got],
                             [("skipped", "HDM_dg_06-03_03_120.c3d")])
            with self.assertRaises(ValueError):
                db.ingest_dir(folder, names="full")
        self.assertEqual(motiondb.client._path_names(
            "/d", ["/d/a/x.bvh", "/d/x.bvh", "/d/b/y.amc", "/d/b/y.c3d"]),
            ["a/x", "x", "b/y.amc", "b/y.c3d"])
        with self.assertRaises(ValueError):
            motiondb.client._path_names("/d", ["/d/x.bvh", "/d/x.bvh"])


def main():
    if not os.path.isfile(os.path.join(DATA, "catalog.csv")):
        message = "motion data not found at %s (set MOTIONDB_DATA)" % DATA
        if os.environ.get("CI") == "true":
            print(message + "; CI requires it", file=sys.stderr)
            return 1
        print("SKIPPED: " + message, file=sys.stderr)
        return 77
    result = unittest.main(argv=[sys.argv[0], "-v"], exit=False).result
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
