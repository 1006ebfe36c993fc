"""Checks of tests/viewer_test.py on what a page drew: the probe's report
(tests/viewer_probe.js: figures' bones and joints in page pixels) and the
page's screenshot. Each check returns a list of problems (empty = passed).
"""
import numpy

# viewer/viewer.js COLORS.
RECORDED = (232, 232, 232)
RECONSTRUCTED = (255, 159, 64)
HIT = (94, 200, 255)
GENERATED = (125, 220, 111)


def read_image(path):
    """The PNG at `path` as an int array (rows, columns, RGB) in 0..255."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image
    image = matplotlib.image.imread(path)
    return (image[:, :, :3] * 255.0).round().astype(numpy.int32)


def canvas_of(probe, image):
    """The canvas part of the screenshot. Chromium takes it in a larger
    viewport than the page ran in (the probe's), and the canvas, the page's
    one flexible box, grows by the difference."""
    h, w = image.shape[:2]
    left, top, right, bottom = probe.get("canvas", [276, 0, w - 276, h - 100])
    view_w, view_h = probe.get("viewport", [w, h])
    return image[int(top):int(bottom + h - view_h), int(left):int(right + w - view_w)]


def count_colour(pixels, rgb, tolerance=40):
    diff = numpy.abs(pixels - numpy.array(rgb)).max(axis=2)
    return int((diff <= tolerance).sum())


def colours_shown(image, probe, colours, minimum=50):
    canvas = canvas_of(probe, image)
    problems = []
    lit = int((canvas.max(axis=2) > 90).sum())
    if lit < 300:
        problems.append("canvas looks blank: %d lit pixels" % lit)
    for name, rgb in colours.items():
        n = count_colour(canvas, rgb)
        if n < minimum:
            problems.append("no %s skeleton on the canvas (%d pixels of its colour)" % (name, n))
    return problems


def bones_by_pair(figure):
    return {(b["a"], b["b"]): b for b in figure["bones"]}


def figures_overlay(probe, tolerance_px):
    """The recorded and the reconstructed figure draw the same bones (by point
    name), each end within `tolerance_px` of the other figure's."""
    figures = probe.get("figures", {})
    if "recorded" not in figures or "reconstructed" not in figures:
        return ["not both figures drawn: %s" % sorted(figures)]
    recorded = bones_by_pair(figures["recorded"])
    reconstructed = bones_by_pair(figures["reconstructed"])
    if set(recorded) != set(reconstructed):
        only_rec = sorted(set(recorded) - set(reconstructed))[:5]
        only_rcn = sorted(set(reconstructed) - set(recorded))[:5]
        return ["the figures draw different bones: recorded only %s, reconstructed only %s" %
                (only_rec, only_rcn)]
    worst, drawn = (0.0, None), 0
    for pair, bone in recorded.items():
        other = reconstructed[pair]
        if bone["from"] is None or other["from"] is None:
            continue
        drawn += 1
        for end in ("from", "to"):
            d = float(numpy.hypot(*numpy.subtract(bone[end], other[end])))
            if d > worst[0]:
                worst = (d, pair)
    if drawn < 5:
        return ["only %d bones drawn by both figures" % drawn]
    if worst[0] > tolerance_px:
        return ["bone %s-%s of the two figures is %.1f px apart (at most %.1f)" %
                (worst[1][0], worst[1][1], worst[0], tolerance_px)]
    return []


def rig_bones(probe):
    """Both figures draw exactly the rig's bones (parent, child)."""
    names, parents = probe["point_names"], probe["point_parents"]
    want = {(names[p], names[i]) for i, p in enumerate(parents) if p >= 0}
    problems = []
    for kind in ("recorded", "reconstructed"):
        got = set(bones_by_pair(probe["figures"][kind]))
        if got != want:
            problems.append("%s bones are not the rig's: extra %s, missing %s" % (
                kind, sorted(got - want)[:5], sorted(want - got)[:5]))
    return problems


def bones_keep_length(probe, recording, max_variation):
    """Every bone joins points whose distance stays nearly constant over the
    recording (standard deviation / mean <= max_variation). A bone across a
    joint changes length as the joint bends (a hip marker to the thigh in a
    breakdance: 0.28); one between two limbs far more (hip to wrist: 0.45)."""
    names = recording["point_names"]
    index = {n: i for i, n in enumerate(names)}
    values = numpy.array([numpy.nan if v is None else v for v in recording["positions"]],
                         dtype=float).reshape(recording["frames"], len(names), 3)
    worst = (0.0, None)
    for a, b in bones_by_pair(probe["figures"]["recorded"]):
        d = numpy.linalg.norm(values[:, index[a]] - values[:, index[b]], axis=1)
        d = d[numpy.isfinite(d)]
        if len(d) < 2 or d.mean() <= 0:
            continue
        variation = float(d.std() / d.mean())
        if variation > worst[0]:
            worst = (variation, (a, b))
    if worst[0] > max_variation:
        return ["bone %s-%s changes length by %.2f of its mean over the take (at most %.2f):"
                " it joins points that do not move together" %
                (worst[1][0], worst[1][1], worst[0], max_variation)]
    return []


def is_reconstructed(rgb):
    r, g, b = (int(c) for c in rgb)
    return r > 70 and r > 1.25 * g and g > 1.25 * b


def is_recorded(rgb):
    return min(rgb) > 150 and max(rgb) - min(rgb) < 40


def reconstruction_on_top(probe, share=0.9):
    """Along the reconstructed figure's bones the canvas shows its colour
    (it is drawn over its recording, not split by depth against it), and
    the recording's joints show around them (the probe's canvas pixels)."""
    pixels = probe.get("pixels")
    if not pixels:
        return ["the probe read no canvas pixels"]
    problems = []
    samples = pixels["bones"]
    found = sum(any(is_reconstructed(p) for p in square) for square in samples)
    if len(samples) < 20:
        problems.append("only %d samples along the reconstructed bones" % len(samples))
    elif found < share * len(samples):
        problems.append("the reconstruction's colour shows at %d of %d points along its bones"
                        " (at least %d %%)" % (found, len(samples), round(100 * share)))
    joints = pixels["joints"]
    shown = sum(any(is_recorded(p) for p in square) for square in joints)
    if shown < share * len(joints):
        problems.append("the recording shows at %d of its %d joints" % (shown, len(joints)))
    return problems


def figure_on_canvas(probe, name):
    """Figure `name` has joints, nearly all of them on the canvas."""
    points = probe["figures"][name]["points"]
    left, top, right, bottom = probe["canvas"]
    inside = sum(left <= x <= right and top <= y <= bottom for x, y in points)
    if len(points) < 5 or inside < 0.9 * len(points):
        return ["%s figure: %d of %d joints on the canvas" % (name, inside, len(points))]
    return []
