"""A small friendly client for motiondb-server (proto/motiondb.proto).

    from motiondb import Client
    with Client("127.0.0.1:50051") as db:
        db.ingest_dir("../shared/data/cmu_asfamc_terryum", jobs=4)
        hits = db.query(motion="16_09", k=5, weights={"left_leg": 2, "head": 0})
        rec = db.reconstruct("16_09")          # rec.positions: frames x points x 3, mm

Every failed call raises MotionDbError carrying the gRPC code and the
server's message unchanged.
"""
import collections
import concurrent.futures
import dataclasses
import hashlib
import math
import os
from typing import Dict, Iterable, List, Optional, Sequence

import grpc
import numpy as np

from ._stubs import pb2, pb2_grpc

BODY_PARTS = ("head", "trunk", "left_arm", "right_arm", "left_leg", "right_leg")
# What ingest_dir picks up (like `motiondb ingest`; .csv tables are left out).
MOTION_EXTENSIONS = (".bvh", ".amc", ".c3d", ".trc")
MAX_BATCH_QUERIES = 1024    # per QueryBatch call (the server's limit)
# grpc.StatusCode by the number a QueryBatchResult carries.
_STATUS_BY_NUMBER = {c.value[0]: c for c in grpc.StatusCode}
_CHUNK_BYTES = 64 * 1024
_FRAMES_PER_CHUNK = 256


class MotionDbError(Exception):
    """A failed RPC: `code` is the grpc.StatusCode, `message` the server's text."""

    def __init__(self, code, message):
        super().__init__("%s: %s" % (code.name, message))
        self.code = code
        self.message = message


def _raise(err: grpc.RpcError):
    raise MotionDbError(err.code(), err.details()) from None


def content_hash(data: bytes) -> str:
    """The server's content hash (core/io/content_hash.h: SHA-256, 64 hex digits).

    For an AMC uploaded with its skeleton the hashed bytes are asf + amc (see
    FindContentRequest in proto/motiondb.proto).
    """
    return hashlib.sha256(data).hexdigest()


def find_asf(amc_path: str) -> str:
    """The ASF skeleton of an AMC, chosen as the server-side tools do: in the
    AMC's folder the .asf whose name is the longest prefix of the AMC's name
    followed by '_' (CMU 10_01.amc -> 10.asf), else the only .asf there."""
    folder = os.path.dirname(amc_path) or "."
    stem = os.path.splitext(os.path.basename(amc_path))[0].lower()
    asfs = sorted(n for n in os.listdir(folder) if n.lower().endswith(".asf"))
    best = ""
    for name in asfs:
        s = os.path.splitext(name)[0].lower()
        if (s == stem or stem.startswith(s + "_")) and len(s) > len(os.path.splitext(best)[0]):
            best = name
    if not best and len(asfs) == 1:
        best = asfs[0]
    if not best:
        raise ValueError("%s: no ASF skeleton found for this AMC (%d .asf files in %s); "
                         "pass asf=" % (amc_path, len(asfs), folder))
    return os.path.join(folder, best)


@dataclasses.dataclass
class IngestResult:
    path: str
    motion: str = ""
    status: str = "failed"      # "ingested", "skipped" or "failed"
    uploaded: bool = False      # False: skipped on the content-hash check alone
    frames: int = 0
    segments: int = 0
    mpjpe_mm: float = 0.0
    fit_seconds: float = 0.0
    error: str = ""


@dataclasses.dataclass
class Hit:
    """A moment of a stored motion near the query: frames [start, end) of
    `motion` (start_s, end_s in seconds), inside its segment `segment`."""
    motion: str
    segment: int
    distance: float
    label: str
    part_distances: Dict[str, float]
    start: int = 0
    end: int = 0
    start_s: float = 0.0
    end_s: float = 0.0
    mirrored: bool = False      # matched the query's mirror image (mirror=True)


@dataclasses.dataclass
class ResegmentResult:
    motion: str
    status: str                 # "resegmented", "unchanged" or "failed"
    segments: int = 0
    error: str = ""


@dataclasses.dataclass
class Reconstruction:
    point_names: List[str]
    fps: float
    first_frame: int
    positions: np.ndarray       # frames x points x 3, millimetres

    @property
    def frames(self) -> int:
        return self.positions.shape[0]

    def times(self) -> np.ndarray:
        return (self.first_frame + np.arange(self.frames)) / self.fps

    def point(self, name: str) -> np.ndarray:
        """frames x 3 trajectory of one joint/marker."""
        return self.positions[:, self.point_names.index(name), :]

    def to_csv(self, path: str) -> None:
        """The CONTRACT position CSV (frame,time_s,NAME_x,...; empty = missing)."""
        with open(path, "w") as f:
            cols = ["frame", "time_s"]
            for n in self.point_names:
                cols += [n + "_x", n + "_y", n + "_z"]
            f.write(",".join(cols) + "\n")
            flat = self.positions.reshape(self.frames, -1)
            for i, row in enumerate(flat):
                frame = self.first_frame + i
                cells = [str(frame), "%.6f" % (frame / self.fps)]
                cells += ["" if math.isnan(v) else "%.4f" % v for v in row]
                f.write(",".join(cells) + "\n")


@dataclasses.dataclass
class GeneratedPart:
    """What one part of a generate() call played: output frames
    [first_frame, end_frame); the switch into the next part spans
    [switch_start, switch_end). frequencies_hz = stored_frequencies_hz x tempo."""
    motion: str
    segment: int                # -1: the whole motion
    frequencies_hz: List[float]
    stored_frequencies_hz: List[float]
    first_frame: int
    end_frame: int
    switch_start: int
    switch_end: int


@dataclasses.dataclass
class Generated(Reconstruction):
    parts: List[GeneratedPart] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Filled(Reconstruction):
    """fill_file/fill_positions: positions with the gaps filled (recorded
    samples as uploaded; NaN only for points_without_data)."""
    filled: np.ndarray = None   # frames x points, True where a sample was filled
    filled_samples: int = 0
    gaps: int = 0
    longest_gap_s: float = 0.0
    points_without_data: List[str] = dataclasses.field(default_factory=list)


def _file_upload(path: str, format: str, asf: Optional[str]):
    """The IngestHeader (file_name, format, total_bytes, an .amc's skeleton)
    and the bytes of a motion file."""
    with open(path, "rb") as f:
        data = f.read()
    fmt = os.path.splitext(path)[1][1:].lower() if format in ("", "auto") else format
    header = pb2.IngestHeader(file_name=os.path.basename(path), format=format,
                              total_bytes=len(data))
    if fmt == "amc":
        asf_path = asf or find_asf(path)
        with open(asf_path, "rb") as f:
            header.asf = f.read()
        header.asf_file_name = os.path.basename(asf_path)
    return header, data


def _file_requests(header, data):
    yield pb2.IngestRequest(header=header)
    for off in range(0, len(data), _CHUNK_BYTES):
        yield pb2.IngestRequest(chunk=data[off:off + _CHUNK_BYTES])


def _frames_array(point_names, positions):
    pos = np.asarray(positions, dtype=np.float32)
    if pos.ndim != 3 or pos.shape[1] != len(point_names) or pos.shape[2] != 3:
        raise ValueError("positions must be frames x %d x 3 (got %s)"
                         % (len(point_names), pos.shape))
    return pos


def _frames_requests(header, point_names, pos, fps):
    """A position upload: `header` with FramesHeader set, then frame chunks."""
    header.frames.CopyFrom(pb2.FramesHeader(point_names=list(point_names), fps=fps,
                                            frames=pos.shape[0]))
    yield pb2.IngestRequest(header=header)
    for start in range(0, pos.shape[0], _FRAMES_PER_CHUNK):
        block = pos[start:start + _FRAMES_PER_CHUNK].reshape(-1)
        yield pb2.IngestRequest(frames=pb2.FrameChunk(positions=block.tolist()))


def _split_part(text: str):
    """"NAME" or "NAME:SEGMENT" -> (NAME, SEGMENT or None)."""
    name, sep, seg = text.rpartition(":")
    if sep and seg.isdigit():
        return name, int(seg)
    return text, None


def _fit_settings(fit: Optional[dict]):
    """fit: {"oscillators", "satellites", "basis", "cuts", "segments"}; segments
    "auto" (the default: cut where the motion changes; AICc sizes unless
    oscillators or satellites are given), "none" or "cuts" (implied by cuts)."""
    fit = fit or {}
    unknown = set(fit) - {"oscillators", "satellites", "basis", "cuts", "segments"}
    if unknown:
        raise ValueError("fit: unknown settings %s" % sorted(unknown))
    segments = fit.get("segments", "cuts" if fit.get("cuts") else "")
    return pb2.FitSettings(oscillators=fit.get("oscillators", 0),
                           satellites=fit.get("satellites", 0),
                           basis=fit.get("basis", ""), cuts=fit.get("cuts", []),
                           segments=segments)


def _query_request(motion, segment, features, file, k, weights, label, offset, asf,
                   mirror=False, tempo_invariant=False):
    if sum(x is not None for x in (motion, features, file)) != 1:
        raise ValueError("query needs exactly one of motion, features or file")
    req = pb2.QueryRequest(weights=weights or {}, label_filter=label, offset=offset,
                           mirror=bool(mirror), tempo_invariant=bool(tempo_invariant))
    if k is not None:
        req.k = k
    if motion is not None:
        req.motion = motion
        req.segment = -1 if segment is None else segment
        req.has_segment = segment is not None
    elif features is not None:
        req.features.values.extend(features)
    else:
        with open(file, "rb") as f:
            req.clip.data = f.read()
        req.clip.file_name = os.path.basename(file)
        if file.lower().endswith(".amc"):
            with open(asf or find_asf(file), "rb") as f:
                req.clip.asf = f.read()
    return req


def _hits(hits) -> List[Hit]:
    return [Hit(h.motion, h.segment, h.distance, h.label, dict(h.part_distances),
                h.start, h.end, h.start_s, h.end_s, h.mirrored)
            for h in hits]


def _result(path: str, reply) -> IngestResult:
    m = reply.motion
    return IngestResult(path=path, motion=m.name,
                        status="skipped" if reply.skipped else "ingested",
                        uploaded=True, frames=m.frames,
                        segments=max(m.segment_count, len(m.segments)),
                        mpjpe_mm=m.mpjpe_mm, fit_seconds=reply.fit_seconds)



def _path_names(root: str, files: Sequence[str]) -> List[str]:
    """Motion names of `files` (found under `root`) as `ingest --names path`
    gives them: the path below `root` without the extension, '/' between
    folders, plus ".EXT" as written where two files would share a name.
    ValueError naming both files when two still would."""
    stems = [os.path.splitext(os.path.relpath(f, root))[0].replace(os.sep, "/") for f in files]
    uses = collections.Counter(stems)
    out = [s + os.path.splitext(f)[1] if uses[s] > 1 else s for s, f in zip(stems, files)]
    first = {}
    for f, name in zip(files, out):
        if name in first:
            raise ValueError("names='path': %s and %s would both be named %r"
                             % (first[name], f, name))
        first[name] = f
    return out

class Client:
    """A connection to motiondb-server. Thread-safe (gRPC channels are)."""

    def __init__(self, server: str = "127.0.0.1:50051", token: Optional[str] = None,
                 timeout: Optional[float] = None, root_certificates: Optional[bytes] = None):
        options = [("grpc.max_receive_message_length", 512 << 20),
                   ("grpc.max_send_message_length", 512 << 20)]
        if root_certificates is not None:
            creds = grpc.ssl_channel_credentials(root_certificates=root_certificates)
            self._channel = grpc.secure_channel(server, creds, options=options)
        else:
            self._channel = grpc.insecure_channel(server, options=options)
        self._stub = pb2_grpc.MotionDbStub(self._channel)
        self._metadata = [("authorization", "Bearer " + token)] if token else None
        self._timeout = timeout

    def close(self) -> None:
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, method, request, timeout=None):
        try:
            return method(request, metadata=self._metadata,
                          timeout=self._timeout if timeout is None else timeout)
        except grpc.RpcError as err:
            _raise(err)

    # --- ingest ---------------------------------------------------------------

    def ingest_file(self, path: str, name: str = "", label: str = "", format: str = "auto",
                    asf: Optional[str] = None, fit: Optional[dict] = None,
                    resume: bool = False) -> IngestResult:
        """Uploads one motion file (an .amc with its skeleton: `asf`, else
        find_asf). The server skips content it already stores; with
        resume=True the client first asks FindContent and skips without
        uploading (costs a hash of the file)."""
        header, data = _file_upload(path, format, asf)
        header.name, header.label = name, label
        header.fit.CopyFrom(_fit_settings(fit))
        if resume:
            stored = self.find_content([content_hash(header.asf + data)])[0]
            if stored:
                m = self.get(stored)
                return IngestResult(path=path, motion=m.name, status="skipped", uploaded=False,
                                    frames=m.frames, segments=len(m.segments),
                                    mpjpe_mm=m.mpjpe_mm)

        return _result(path, self._call(self._stub.Ingest, _file_requests(header, data)))

    def ingest_dir(self, path: str, jobs: int = 2, label: str = "", asf: Optional[str] = None,
                   fit: Optional[dict] = None, resume: bool = False,
                   names: str = "stem") -> List[IngestResult]:
        """Ingests every .bvh/.amc/.c3d/.trc under `path` with `jobs` parallel
        streams. A failing file does not stop the others: its result has
        status "failed" and the error. `names` as `motiondb ingest --names`:
        "stem" (the file name without extension) or "path" (the path below
        `path`, plus ".EXT" where two files share it); ValueError for names
        that would still collide, before anything is uploaded."""
        if names not in ("stem", "path"):
            raise ValueError("names: %r is neither 'stem' nor 'path'" % names)
        files = sorted(os.path.join(root, n) for root, _, found in os.walk(path)
                       for n in found if os.path.splitext(n)[1].lower() in MOTION_EXTENSIONS)
        motion_names = _path_names(path, files) if names == "path" else [""] * len(files)

        def one(p, name):
            try:
                return self.ingest_file(p, name=name, label=label, asf=asf, fit=fit,
                                        resume=resume)
            except (MotionDbError, OSError, ValueError) as err:
                return IngestResult(path=p, error=str(err))

        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            return list(pool.map(one, files, motion_names))

    def ingest_positions(self, name: str, point_names: Sequence[str], positions, fps: float,
                         label: str = "", fit: Optional[dict] = None) -> IngestResult:
        """Uploads positions (frames x points x 3, mm; NaN = missing) without a file."""
        pos = _frames_array(point_names, positions)
        header = pb2.IngestHeader(name=name, label=label, fit=_fit_settings(fit))
        return _result(name, self._call(self._stub.Ingest,
                                        _frames_requests(header, point_names, pos, fps)))

    def fill_file(self, path: str, format: str = "auto", asf: Optional[str] = None) -> "Filled":
        """The recording of a motion file with every missing sample of a point
        that has data somewhere filled by the server (nothing is stored)."""
        header, data = _file_upload(path, format, asf)
        return self._fill(_file_requests(header, data))

    def fill_positions(self, point_names: Sequence[str], positions, fps: float) -> "Filled":
        """fill_file for positions (frames x points x 3, mm; NaN = missing)."""
        pos = _frames_array(point_names, positions)
        header = pb2.IngestHeader(name="fill")
        return self._fill(_frames_requests(header, point_names, pos, fps))

    def _fill(self, requests) -> "Filled":
        head, parts, flags = None, [], []
        try:
            for chunk in self._stub.Fill(requests, metadata=self._metadata,
                                         timeout=self._timeout):
                head = head or chunk
                parts.append(np.asarray(chunk.positions, dtype=np.float64))
                flags.append(np.asarray(chunk.filled, dtype=bool))
        except grpc.RpcError as err:
            _raise(err)
        points = len(head.point_names)
        positions = np.concatenate(parts).reshape(-1, points, 3)
        if positions.shape[0] != head.total_frames:
            raise MotionDbError(grpc.StatusCode.DATA_LOSS, "fill: got %d of %d frames"
                                % (positions.shape[0], head.total_frames))
        return Filled(list(head.point_names), head.fps, 0, positions,
                      np.concatenate(flags).reshape(-1, points), head.filled_samples,
                      head.gaps, head.longest_gap_s, list(head.points_without_data))

    def find_content(self, hashes: Iterable[str]) -> List[str]:
        """For each content hash the motion storing it, or ""."""
        reply = self._call(self._stub.FindContent,
                           pb2.FindContentRequest(content_hashes=list(hashes)))
        return list(reply.motions)

    # --- query / reconstruct ----------------------------------------------------

    def query(self, motion: Optional[str] = None, segment: Optional[int] = None,
              features: Optional[Sequence[float]] = None, file: Optional[str] = None,
              k: Optional[int] = None, weights: Optional[Dict[str, float]] = None,
              label: str = "", offset: int = 0, asf: Optional[str] = None,
              mirror: bool = False, tempo_invariant: bool = False) -> List[Hit]:
        """The k moments of stored motions nearest a stored motion (or one of
        its segments), a feature vector or a motion file, each with its span
        (Hit.start/end frames, start_s/end_s seconds); overlapping moments of
        one motion are one hit. weights: part -> w >= 0 (missing parts weigh
        1). Sorted by distance, the query motion excluded. Queries must be at
        least 1 s long (INVALID_ARGUMENT otherwise).

        mirror=True also matches the query's left/right mirror image (left and
        right arms and legs swapped): each moment scores the nearer of the two
        and Hit.mirrored says which; weights apply to the stored motion's
        parts. tempo_invariant=True ignores the absolute tempo but keeps the
        parts' rhythms relative to each other (docs/server.md)."""
        reply = self._call(self._stub.Query, _query_request(
            motion, segment, features, file, k, weights, label, offset, asf,
            mirror, tempo_invariant))
        return _hits(reply.hits)

    def query_batch(self, queries: Sequence[dict]) -> List[object]:
        """Many queries in QueryBatch calls of up to 1024. Each dict takes the
        keyword arguments of query() (motion/segment, features or file; k,
        weights, label, offset, asf, mirror, tempo_invariant). Returns one
        entry per query, in order: its list of Hit, or the MotionDbError that
        entry alone got."""
        requests = []
        for i, q in enumerate(queries):
            unknown = set(q) - {"motion", "segment", "features", "file", "k", "weights",
                                "label", "offset", "asf", "mirror", "tempo_invariant"}
            if unknown:
                raise ValueError("queries[%d]: unknown keys %s" % (i, sorted(unknown)))
            requests.append(_query_request(
                q.get("motion"), q.get("segment"), q.get("features"), q.get("file"),
                q.get("k"), q.get("weights"), q.get("label", ""), q.get("offset", 0),
                q.get("asf"), q.get("mirror", False), q.get("tempo_invariant", False)))
        out: List[object] = []
        for first in range(0, len(requests), MAX_BATCH_QUERIES):
            reply = self._call(self._stub.QueryBatch, pb2.QueryBatchRequest(
                queries=requests[first:first + MAX_BATCH_QUERIES]))
            for r in reply.results:
                if r.code == 0:
                    out.append(_hits(r.hits))
                else:
                    out.append(MotionDbError(
                        _STATUS_BY_NUMBER.get(r.code, grpc.StatusCode.UNKNOWN), r.message))
        return out

    def resegment(self, motion: Optional[str] = None, fit: Optional[dict] = None,
                  all: bool = False) -> List[ResegmentResult]:
        """Refits stored motions from their kept recordings (fit as for ingest;
        automatic segmentation by default) and replaces their models. One
        motion, or every one with all=True (motions already segmented with
        these settings come back "unchanged", so a broken run can be repeated;
        one without a kept recording is "failed")."""
        if (motion is None) == (not all):
            raise ValueError("resegment needs exactly one of motion or all=True")
        names = [m.name for m in self.list()] if all else [motion]
        out = []
        for name in names:
            req = pb2.ResegmentRequest(motion=name, fit=_fit_settings(fit))
            try:
                reply = self._stub.Resegment(req, metadata=self._metadata,
                                             timeout=self._timeout)
            except grpc.RpcError as err:
                if not all:
                    _raise(err)
                out.append(ResegmentResult(name, "failed", error="%s: %s" % (
                    err.code().name, err.details())))
                continue
            out.append(ResegmentResult(
                name, "unchanged" if reply.unchanged else "resegmented",
                max(reply.motion.segment_count, len(reply.motion.segments))))
        return out

    def reconstruct(self, motion: str, segment: Optional[int] = None,
                    frames_per_chunk: int = 0) -> Reconstruction:
        """The stored network evaluated at the original frames (one segment's
        frames when `segment` is given)."""
        req = pb2.ReconstructRequest(motion=motion, segment=segment or 0,
                                     has_segment=segment is not None,
                                     frames_per_chunk=frames_per_chunk)
        return self._positions("reconstruct", self._stub.Reconstruct, req)[0]

    def extend(self, motion: str, seconds: float, from_frame: Optional[int] = None,
               frames_per_chunk: int = 0) -> Reconstruction:
        """A stored motion continued past its last frame (or past `from_frame`:
        fitted on the frames before it) by its generator: the fitted frames
        reconstructed, then `seconds` more, frame numbers continuing."""
        req = pb2.ExtendRequest(motion=motion, seconds=seconds,
                                frames_per_chunk=frames_per_chunk)
        if from_frame is not None:
            req.from_frame = from_frame
        return self._positions("extend", self._stub.Extend, req)[0]

    def generate(self, motion: str, segment: Optional[int] = None,
                 tempo: Optional[float] = None, seconds: Optional[float] = None,
                 then: Sequence = (), transition: Optional[float] = None,
                 frames_per_chunk: int = 0) -> "Generated":
        """Motion generated by stored networks: `motion` (one `segment` of it)
        at `tempo` for `seconds` (default: the recorded durations / tempo),
        then each of `then` ("NAME", "NAME:SEGMENT" or (NAME, SEGMENT))
        through the switching module over `transition` seconds."""
        parts = [pb2.GeneratePart(motion=motion, segment=segment or 0,
                                  has_segment=segment is not None)]
        for item in then:
            name, seg = item if isinstance(item, tuple) else _split_part(item)
            parts.append(pb2.GeneratePart(motion=name, segment=seg or 0,
                                          has_segment=seg is not None))
        req = pb2.GenerateRequest(parts=parts, frames_per_chunk=frames_per_chunk)
        if tempo is not None:
            req.tempo = tempo
        if seconds is not None:
            req.seconds = seconds
        if transition is not None:
            req.transition_s = transition
        rec, first = self._positions("generate", self._stub.Generate, req)
        played = [GeneratedPart(p.motion, p.segment, list(p.frequencies_hz),
                                list(p.stored_frequencies_hz), p.first_frame, p.end_frame,
                                p.switch_start, p.switch_end)
                  for p in (first.generated if first is not None else [])]
        return Generated(rec.point_names, rec.fps, rec.first_frame, rec.positions, played)

    def _positions(self, what, method, req):
        """Reads a stream of ReconstructChunk: (Reconstruction, first chunk)."""
        names, fps, total, first, head, parts = [], 0.0, 0, None, None, []
        try:
            for chunk in method(req, metadata=self._metadata, timeout=self._timeout):
                if head is None:
                    head = chunk
                    names, fps, total = list(chunk.point_names), chunk.fps, chunk.total_frames
                    first = chunk.first_frame
                parts.append(np.asarray(chunk.positions, dtype=np.float64))
        except grpc.RpcError as err:
            _raise(err)
        flat = np.concatenate(parts) if parts else np.zeros(0)
        positions = flat.reshape(-1, len(names), 3)
        if positions.shape[0] != total:
            raise MotionDbError(grpc.StatusCode.DATA_LOSS, "%s: got %d of %d frames"
                                % (what, positions.shape[0], total))
        return Reconstruction(names, fps, first or 0, positions), head

    # --- catalog ------------------------------------------------------------------

    def get(self, motion: str):
        """The stored motion (a motiondb_pb2.MotionInfo with segments and points)."""
        return self._call(self._stub.GetMotion, pb2.GetMotionRequest(motion=motion))

    def list(self, label: str = "", page_size: int = 0):
        """Summaries (MotionInfo without segments/points) of every stored motion
        in name order, read page by page (page_size 0 = the server's 1000)."""
        out, token = [], ""
        while True:
            reply = self._call(self._stub.ListMotions, pb2.ListMotionsRequest(
                label_filter=label, page_size=page_size, page_token=token))
            out.extend(reply.motions)
            token = reply.next_page_token
            if not token:
                return out

    def delete(self, motion: str) -> bool:
        return self._call(self._stub.DeleteMotion,
                          pb2.DeleteMotionRequest(motion=motion)).deleted

    def stats(self) -> dict:
        r = self._call(self._stub.Stats, pb2.StatsRequest())
        return {"motions": r.motions, "segments": r.segments,
                "indexed_segments": r.indexed_segments,
                "indexed_windows": r.indexed_windows, "db_bytes": r.db_bytes,
                "integrity": r.integrity, "schema_version": r.schema_version}
