"""Python client for motiondb-server; see client.py and docs/clients.md."""
from .client import (BODY_PARTS, MOTION_EXTENSIONS, Client, Filled, Generated, GeneratedPart, Hit,
                     IngestResult, MotionDbError, Reconstruction, ResegmentResult,
                     content_hash, find_asf)
from ._stubs import pb2, pb2_grpc
from .positions import mpjpe_mm, read_position_csv

__all__ = ["BODY_PARTS", "MOTION_EXTENSIONS", "Client", "Filled", "Generated", "GeneratedPart", "Hit",
           "IngestResult", "MotionDbError", "Reconstruction", "ResegmentResult",
           "content_hash", "find_asf", "mpjpe_mm", "pb2", "pb2_grpc", "read_position_csv"]
