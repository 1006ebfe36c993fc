#!/usr/bin/env python3
"""The browser viewer in headless Chromium against a real motiondb-server.

Ingests a synthetic corpus, serves it with --http and --token, and opens the
page with ?motion=...&weights=...&hit=0&phase=... (the page moves those
sliders through their input events, opens hit 0 beside the query and
pauses). Chromium writes a screenshot and the final DOM; the test checks
that the page loaded with no console or page errors, that the canvas shows
the recorded, reconstructed and hit skeletons (pixel colours of the
screenshot), and that the hit order after the sliders moved is the order
`motiondb query --weights` (gRPC) gives for those weights, and differs from
the default order. The screenshot is kept in $MOTIONDB_BINARY_DIR/
test-artifacts/. Exit 77 (skipped) when Chromium is missing, unless CI is set.
"""
import html.parser
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

BIN = os.environ.get("MOTIONDB_BINARY_DIR", os.path.join(os.path.dirname(__file__), "..", "build"))
TOKEN = "viewer-test-token"
QUERY_MOTION = "synth_walk_000"
# Tried in order: the first that reorders the default hits is used.
WEIGHT_SETS = [
    {"left_leg": 0, "right_leg": 0},
    {"head": 0, "trunk": 0, "left_leg": 0, "right_leg": 0},
    {"left_arm": 2, "right_arm": 2, "left_leg": 0.2, "right_leg": 0.2},
    {"head": 2, "trunk": 0, "left_arm": 0, "right_arm": 0},
]
# viewer/viewer.js COLORS.
RECONSTRUCTED = (255, 159, 64)
HIT = (94, 200, 255)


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


class Server:
    """motiondb-server with --http on free loopback ports."""

    def __init__(self, db, log_dir):
        self.out = open(os.path.join(log_dir, "server.out"), "w+")
        self.err = open(os.path.join(log_dir, "server.err"), "w+")
        self.proc = subprocess.Popen(
            [os.path.join(BIN, "motiondb-server"), "--db", db, "--listen", "127.0.0.1:0",
             "--http", "127.0.0.1:0", "--token", TOKEN], stdout=self.out, stderr=self.err)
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


def count_colour(image, rgb, tolerance=40):
    import numpy
    pixels = (image[:, :, :3] * 255.0).astype(numpy.int32)
    diff = numpy.abs(pixels - numpy.array(rgb)).max(axis=2)
    return int((diff <= tolerance).sum())


def check_screenshot(path, failures):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image
    image = matplotlib.image.imread(path)
    h, w = image.shape[:2]
    # The canvas is the middle column of the page (side panels 276 px).
    canvas = image[20:h - 80, 300:w - 300]
    import numpy
    lit = int((canvas[:, :, :3].max(axis=2) > 0.35).sum())
    if lit < 300:
        failures.append("canvas looks blank: %d lit pixels" % lit)
    for name, rgb in (("reconstructed", RECONSTRUCTED), ("hit", HIT)):
        n = count_colour(canvas, rgb)
        if n < 50:
            failures.append("no %s skeleton on the canvas (%d pixels of its colour)" % (name, n))
    return lit


def console_problems(stderr):
    bad = []
    for line in stderr.splitlines():
        if "Uncaught" in line or "Failed to load resource" in line:
            bad.append(line)
        elif ":CONSOLE" in line and "GL Driver Message" not in line:
            bad.append(line)
    return bad


def main():
    chromium = find_chromium()
    if chromium is None:
        ci = os.environ.get("CI", "").lower() in ("1", "true", "yes")
        print("chromium not found (Debian package 'chromium'; scripts/install-deps.sh)%s" %
              ("; CI requires it" if ci else ": skipped"))
        return 1 if ci else 77
    tmp = tempfile.mkdtemp(prefix="motiondb-viewer-test")
    artifacts = os.path.join(BIN, "test-artifacts")
    os.makedirs(artifacts, exist_ok=True)
    server = None
    started = time.time()
    try:
        corpus = os.path.join(tmp, "synth")
        run([os.path.join(BIN, "motiondb"), "synth", "--out", corpus, "--count", "8",
             "--seed", "3", "--max-seconds", "5"])
        server = Server(os.path.join(tmp, "db.sqlite"), tmp)
        for style in sorted(os.listdir(corpus)):
            if os.path.isdir(os.path.join(corpus, style)):
                run([os.path.join(BIN, "motiondb"), "ingest", os.path.join(corpus, style),
                     "--server", server.grpc, "--token", TOKEN, "--label", style])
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
        shot = os.path.join(artifacts, "viewer.png")
        if os.path.exists(shot):
            os.remove(shot)
        url = "http://%s/?motion=%s&weights=%s&hit=0&phase=0.3#token=%s" % (
            server.http, QUERY_MOTION, ",".join("%s:%g" % kv for kv in weights.items()), TOKEN)
        browser = subprocess.run(
            [chromium, "--headless=new", "--no-sandbox", "--disable-gpu",
             "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars",
             "--window-size=1280,800", "--virtual-time-budget=30000", "--enable-logging=stderr",
             "--v=0", "--no-first-run", "--user-data-dir=" + os.path.join(tmp, "profile"),
             "--screenshot=" + shot, "--dump-dom", url],
            capture_output=True, text=True, timeout=90)
        with open(os.path.join(artifacts, "viewer.dom.html"), "w") as f:
            f.write(browser.stdout)
        with open(os.path.join(artifacts, "viewer.chromium.log"), "w") as f:
            f.write(browser.stderr)
        failures = []
        dom = DomReader()
        dom.feed(browser.stdout)
        if dom.body.get("data-state") != "ready":
            failures.append("page never became ready: body %s" % dom.body)
        if dom.errors:
            failures.append("page errors: %s" % dom.errors)
        failures += ["console: " + line for line in console_problems(browser.stderr)]
        if dom.hits != expected:
            failures.append("hits after moving the sliders %s\n  differ from gRPC's %s" %
                            (dom.hits, expected))
        if dom.hits == default:
            failures.append("moving the sliders did not change the hit order")
        if dom.body.get("data-hit") != expected[0][0]:
            failures.append("hit 0 not opened: body %s" % dom.body)
        lit = 0
        if not os.path.exists(shot):
            failures.append("no screenshot written: %s" % browser.stderr[-2000:])
        else:
            lit = check_screenshot(shot, failures)
        print("weights %s; %d hits; %d lit canvas pixels; %.1f s (server and corpus %.1f s);"
              " screenshot %s" % (weights, len(dom.hits), lit, time.time() - started, setup_s,
                                  shot))
        for f in failures:
            print("FAIL:", f)
        return 1 if failures else 0
    finally:
        if server is not None:
            server.stop()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
