#!/usr/bin/env python3
"""The browser viewer in headless Chromium against a real motiondb-server.

Ingests a synthetic corpus (and CMU 85_12, a marker take, from the shared
data), serves it with --http and --token, and opens the page four times:

- hits: ?motion=...&weights=...&hit=0&phase=0.3 (the page types those
  weights, opens hit 0 beside the query and pauses). The hit order must be
  the one `motiondb query --weights` (gRPC) gives for those weights, and
  differ from the default order; the canvas must show the recorded,
  reconstructed and hit skeletons (pixel colours of the screenshot).
- generate: &weights=left_arm:3&generate=tempo:1.5,seconds:4,then:OTHER.
  The weight box must show 3 (beyond the sliders' old end, 2) and the
  query must send 3; the generated take must arrive and be drawn beside
  the query.
- extend: &extend=2; the extended take must arrive and be drawn.
- markers: 85_12 paused at 40 %.

On every page the recorded and the reconstructed figure must draw the same
bones, their ends within 2 px at the page's camera; on the synthetic (BVH)
takes those bones are the rig's (point_parents); on 85_12 every bone must
join markers whose distance stays nearly constant over the take, and the
screenshot must show the reconstruction's colour along its bones (drawn on
top, not split by depth against its recording) and the recording's joints.

The test serves a copy of build/viewer with tests/viewer_probe.js added,
which reports the requests the page sends and what it draws. Screenshots
and DOMs are kept in $MOTIONDB_BINARY_DIR/test-artifacts/ (viewer.png is
the hits page). Exit 77 (skipped) when Chromium is missing, unless CI is
set; without the shared data the markers page is skipped (CI: a failure).
"""
import html.parser
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

import viewer_checks

SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
BIN = os.environ.get("MOTIONDB_BINARY_DIR", os.path.join(SOURCE, "build"))
DATA = os.environ.get("MOTIONDB_DATA") or os.path.join(SOURCE, "..", "shared", "data")
MARKER_TAKE = "numediart_mocaprecovery/85_12.c3d"
CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
TOKEN = "viewer-test-token"
QUERY_MOTION = "synth_walk_000"
# Tried in order: the first that reorders the default hits is used.
WEIGHT_SETS = [
    {"left_leg": 0, "right_leg": 0},
    {"head": 0, "trunk": 0, "left_leg": 0, "right_leg": 0},
    {"left_arm": 2, "right_arm": 2, "left_leg": 0.2, "right_leg": 0.2},
    {"head": 2, "trunk": 0, "left_arm": 0, "right_arm": 0},
]


def find_chromium():
    for name in (os.environ.get("MOTIONDB_CHROMIUM", ""), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def run(args):
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise AssertionError("%s failed (%d): %s" % (args[:2], proc.returncode, proc.stderr))
    return proc.stdout


def probed_root(tmp):
    """A copy of build/viewer whose page loads tests/viewer_probe.js first."""
    root = os.path.join(tmp, "viewer")
    shutil.copytree(os.path.join(BIN, "viewer"), root)
    shutil.copy(os.path.join(SOURCE, "tests", "viewer_probe.js"), root)
    index = os.path.join(root, "index.html")
    with open(index) as f:
        page = f.read()
    three = '<script src="three.min.js"></script>'
    if three not in page:
        raise AssertionError("index.html no longer loads three.min.js as the test expects")
    with open(index, "w") as f:
        f.write(page.replace(three, three + '\n<script src="viewer_probe.js"></script>', 1))
    return root


class Server:
    """motiondb-server with --http on free loopback ports."""

    def __init__(self, db, log_dir, http_root):
        self.out = open(os.path.join(log_dir, "server.out"), "w+")
        self.err = open(os.path.join(log_dir, "server.err"), "w+")
        self.proc = subprocess.Popen(
            [os.path.join(BIN, "motiondb-server"), "--db", db, "--listen", "127.0.0.1:0",
             "--http", "127.0.0.1:0", "--http-root", http_root, "--token", TOKEN],
            stdout=self.out, stderr=self.err)
        deadline = time.time() + 30
        while time.time() < deadline:
            self.out.seek(0)
            text = self.out.read()
            if "http on " in text and text.endswith("\n"):
                self.grpc = text.split("listening on ", 1)[1].split()[0]
                self.http = text.split("http on ", 1)[1].split()[0]
                return
            if self.proc.poll() is not None:
                self.err.seek(0)
                raise AssertionError("server exited: " + self.err.read())
            time.sleep(0.02)
        raise AssertionError("server printed no 'http on' line")

    def get(self, path):
        request = urllib.request.Request("http://%s%s" % (self.http, path),
                                         headers={"Authorization": "Bearer " + TOKEN})
        with urllib.request.urlopen(request, timeout=60) as reply:
            return json.loads(reply.read())

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)
        self.out.close()
        self.err.close()


class DomReader(html.parser.HTMLParser):
    """The body's data attributes, the hits in order, the error list."""

    def __init__(self):
        super().__init__()
        self.body, self.hits, self.errors = {}, [], []
        self.in_errors = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "body":
            self.body = a
        elif tag == "ul" and a.get("id") == "errors":
            self.in_errors = True
        elif tag == "li" and self.in_errors:
            self.errors.append("")
        elif tag == "li" and "data-motion" in a and "data-distance" in a:
            self.hits.append((a["data-motion"], int(a["data-segment"]), int(a["data-start"]),
                              int(a["data-end"])))

    def handle_endtag(self, tag):
        if tag == "ul":
            self.in_errors = False

    def handle_data(self, data):
        if self.in_errors and self.errors:
            self.errors[-1] += data


def grpc_order(server, weights):
    args = [os.path.join(BIN, "motiondb"), "query", "--server", server.grpc, "--token", TOKEN,
            "--motion", QUERY_MOTION, "-k", "10", "--json"]
    if weights:
        args += ["--weights", ",".join("%s=%g" % kv for kv in weights.items())]
    hits = json.loads(run(args))["hits"]
    return [(h["motion"], h["segment"], h["start"], h["end"]) for h in hits]


def console_problems(stderr):
    bad = []
    for line in stderr.splitlines():
        if "Uncaught" in line or "Failed to load resource" in line:
            bad.append(line)
        elif ":CONSOLE" in line and "GL Driver Message" not in line:
            bad.append(line)
    return bad


class Page:
    """One page load: its DOM, probe report and screenshot; `failures` gets
    what went wrong, prefixed by the page's name."""

    def __init__(self, chromium, server, tmp, name, query, failures):
        artifacts = os.path.join(BIN, "test-artifacts")
        os.makedirs(artifacts, exist_ok=True)
        stem = "viewer" if name == "hits" else "viewer-" + name
        self.shot = os.path.join(artifacts, stem + ".png")
        if os.path.exists(self.shot):
            os.remove(self.shot)
        self.name, self.failures = name, failures
        url = "http://%s/?%s#token=%s" % (server.http, query, TOKEN)
        browser = subprocess.run(
            [chromium, "--headless=new", "--no-sandbox", "--disable-gpu",
             "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars",
             "--window-size=1280,800", "--virtual-time-budget=30000", "--enable-logging=stderr",
             "--v=0", "--no-first-run", "--user-data-dir=" + os.path.join(tmp, "profile-" + name),
             "--screenshot=" + self.shot, "--dump-dom", url],
            capture_output=True, text=True, timeout=150)
        with open(os.path.join(artifacts, stem + ".dom.html"), "w") as f:
            f.write(browser.stdout)
        with open(os.path.join(artifacts, stem + ".chromium.log"), "w") as f:
            f.write(browser.stderr)
        self.dom = DomReader()
        self.dom.feed(browser.stdout)
        self.probe = json.loads(self.dom.body.get("data-probe") or "{}")
        if self.dom.body.get("data-state") != "ready":
            self.fail("page never became ready: body %s" % sorted(self.dom.body))
        if self.dom.errors:
            self.fail("page errors: %s" % self.dom.errors)
        for line in console_problems(browser.stderr):
            self.fail("console: " + line)
        if not self.probe:
            self.fail("the probe reported nothing")
        self.image = None
        if not os.path.exists(self.shot):
            self.fail("no screenshot written: %s" % browser.stderr[-2000:])
        else:
            self.image = viewer_checks.read_image(self.shot)

    def fail(self, text):
        self.failures.append("%s: %s" % (self.name, text))

    def check(self, problems):
        for p in problems:
            self.fail(p)


def check_hits_page(page, weights, expected, default):
    if page.dom.hits != expected:
        page.fail("hits after typing the weights %s\n  differ from gRPC's %s" %
                  (page.dom.hits, expected))
    if page.dom.hits == default:
        page.fail("typing the weights did not change the hit order")
    if page.dom.body.get("data-hit") != expected[0][0]:
        page.fail("hit 0 not opened: body %s" % page.dom.body)
    if page.image is not None:
        page.check(viewer_checks.colours_shown(
            page.image, page.probe,
            {"reconstructed": viewer_checks.RECONSTRUCTED, "hit": viewer_checks.HIT}))


def check_weights_page(page):
    shown = page.probe.get("weights", {}).get("left_arm")
    if shown is None or float(shown) != 3:
        page.fail("the left_arm weight shows %r, not 3" % shown)
    queries = page.probe.get("queries", [])
    sent = queries[-1].get("weights", {}).get("left_arm") if queries else None
    if sent != 3:
        page.fail("the last query sent left_arm weight %r, not 3" % sent)


def check_generated(page, route, frames_expected):
    """The page fetched one `route` take of `frames_expected` frames and
    plays it beside the query."""
    takes = [t for t in page.probe.get("takes", []) if "/%s?" % route in t["url"]]
    if len(takes) != 1 or takes[0]["status"] != 200:
        page.fail("expected one answered %s request, got %s" % (route, takes))
    elif takes[0]["frames"] != frames_expected:
        page.fail("%s sent %d frames, expected %d" % (route, takes[0]["frames"], frames_expected))
    if page.dom.body.get("data-generated") != str(frames_expected):
        page.fail("the page reports %r generated frames" % page.dom.body.get("data-generated"))
    if page.probe.get("side_kind") != "generated":
        page.fail("the figure beside the query is %r, not the generated take" %
                  page.probe.get("side_kind"))
    else:
        page.check(viewer_checks.figure_on_canvas(page.probe, "side"))
    if page.image is not None:
        page.check(viewer_checks.colours_shown(page.image, page.probe,
                                               {"generated": viewer_checks.GENERATED}))


def check_figures(page, server, motion):
    """One bone set for both figures, overlaid; the rig's bones when the
    motion has a hierarchy, else bones that keep their length."""
    page.check(viewer_checks.figures_overlay(page.probe, 2.0))
    if page.probe.get("point_parents"):
        page.check(viewer_checks.rig_bones(page.probe))
    else:
        recording = server.get("/api/motions/%s/recording" % motion)
        page.check(viewer_checks.bones_keep_length(page.probe, recording, 0.35))
    page.check(viewer_checks.reconstruction_on_top(page.probe))


def ingest_corpus(server, tmp):
    corpus = os.path.join(tmp, "synth")
    run([os.path.join(BIN, "motiondb"), "synth", "--out", corpus, "--count", "8",
         "--seed", "3", "--max-seconds", "5"])
    for style in sorted(os.listdir(corpus)):
        if os.path.isdir(os.path.join(corpus, style)):
            run([os.path.join(BIN, "motiondb"), "ingest", os.path.join(corpus, style),
                 "--server", server.grpc, "--token", TOKEN, "--label", style])


def other_motion(server):
    """A stored synthetic motion of another style than the query's."""
    names = [m["name"] for m in server.get("/api/motions")["motions"]]
    others = [n for n in names if n.startswith("synth_") and not n.startswith("synth_walk")]
    if not others:
        raise AssertionError("no motion of another style in %s" % names)
    return others[0]


def main():
    chromium = find_chromium()
    if chromium is None:
        print("chromium not found (Debian package 'chromium'; scripts/install-deps.sh)%s" %
              ("; CI requires it" if CI else ": skipped"))
        return 1 if CI else 77
    tmp = tempfile.mkdtemp(prefix="motiondb-viewer-test")
    server = None
    started = time.time()
    failures = []
    try:
        server = Server(os.path.join(tmp, "db.sqlite"), tmp, probed_root(tmp))
        ingest_corpus(server, tmp)
        marker_take = os.path.join(DATA, MARKER_TAKE)
        have_markers = os.path.exists(marker_take)
        if have_markers:
            run([os.path.join(BIN, "motiondb"), "ingest", marker_take, "--server", server.grpc,
                 "--token", TOKEN])
        elif CI:
            failures.append("no %s (set MOTIONDB_DATA)" % marker_take)
        info = server.get("/api/motions/" + QUERY_MOTION)
        default = grpc_order(server, None)
        weights, expected = None, None
        for candidate in WEIGHT_SETS:
            order = grpc_order(server, candidate)
            if order != default:
                weights, expected = candidate, order
                break
        if weights is None:
            print("FAIL: no weight set reorders the hits of %s" % QUERY_MOTION)
            return 1
        setup_s = time.time() - started

        page = Page(chromium, server, tmp, "hits", "motion=%s&weights=%s&hit=0&phase=0.3" % (
            QUERY_MOTION, ",".join("%s:%g" % kv for kv in weights.items())), failures)
        check_hits_page(page, weights, expected, default)
        check_figures(page, server, QUERY_MOTION)

        then = other_motion(server)
        page = Page(chromium, server, tmp, "generate",
                    "motion=%s&weights=left_arm:3&generate=tempo:1.5,seconds:4,then:%s"
                    "&phase=0.5" % (QUERY_MOTION, then), failures)
        check_weights_page(page)
        check_generated(page, "generate", round(4 * info["fps"]))
        check_figures(page, server, QUERY_MOTION)

        page = Page(chromium, server, tmp, "extend",
                    "motion=%s&extend=2&phase=0.9" % QUERY_MOTION, failures)
        check_generated(page, "extend", info["frames"] + round(2 * info["fps"]))

        if have_markers:
            page = Page(chromium, server, tmp, "markers", "motion=85_12&phase=0.4", failures)
            check_figures(page, server, "85_12")
        else:
            print("skipped the marker take: no %s" % marker_take)
        print("weights %s; then %s; %.1f s (server and corpus %.1f s); screenshots in %s" % (
            weights, then, time.time() - started, setup_s, os.path.join(BIN, "test-artifacts")))
        for f in failures:
            print("FAIL:", f)
        return 1 if failures else 0
    finally:
        if server is not None:
            server.stop()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
