"""The generated gRPC modules, built into motiondb/_pb/ when the package is
installed (`pip install ./clients/python`; see docs/clients.md)."""
try:
    from ._pb import motiondb_pb2 as pb2
    from ._pb import motiondb_pb2_grpc as pb2_grpc
except ImportError as e:  # running from the source tree, not installed
    raise ImportError(
        "motiondb: the generated stubs (motiondb._pb) are missing; install the "
        "package: python3 -m venv --system-site-packages VENV && "
        "VENV/bin/pip install --no-build-isolation ./clients/python") from e
