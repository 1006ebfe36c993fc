"""Finds the generated gRPC modules (motiondb_pb2, motiondb_pb2_grpc).

They are generated at build time into BUILD_DIR/python (CMake target
motiondb_python_stubs) and never committed. Looked up, in order: already
importable (PYTHONPATH), $MOTIONDB_PY_STUBS, then build*/python of the checkout
this package sits in.
"""
import glob
import importlib
import os
import sys


def _load():
    try:
        return (importlib.import_module("motiondb_pb2"),
                importlib.import_module("motiondb_pb2_grpc"))
    except ImportError:
        pass
    candidates = []
    if os.environ.get("MOTIONDB_PY_STUBS"):
        candidates.append(os.environ["MOTIONDB_PY_STUBS"])
    repo = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
    candidates.append(os.path.join(repo, "build", "python"))
    candidates.extend(sorted(glob.glob(os.path.join(repo, "build*", "python"))))
    for path in candidates:
        if os.path.isfile(os.path.join(path, "motiondb_pb2_grpc.py")):
            sys.path.insert(0, path)
            return (importlib.import_module("motiondb_pb2"),
                    importlib.import_module("motiondb_pb2_grpc"))
    raise ImportError(
        "motiondb: generated stubs motiondb_pb2*.py not found; build the "
        "motiondb_python_stubs target (scripts/build.sh) and put BUILD_DIR/python "
        "on PYTHONPATH or in $MOTIONDB_PY_STUBS (searched: %s)" % ", ".join(candidates))


pb2, pb2_grpc = _load()
