"""Generates the gRPC stubs into the built package (motiondb/_pb/).

The stubs are made from ../../proto/motiondb.proto by the protoc and
grpc_python_plugin that Debian's protobuf-compiler and protobuf-compiler-grpc
install, so they always match the server's proto; they are never committed.
"""
import os
import shutil
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "proto"))


def _tool(env, name, fallback):
    path = os.environ.get(env) or shutil.which(name) or fallback
    if not os.path.exists(path):
        raise SystemExit("motiondb: %s not found (set $%s; Debian: apt-get install "
                         "protobuf-compiler protobuf-compiler-grpc)" % (name, env))
    return path


class BuildPyWithStubs(build_py):
    def run(self):
        super().run()
        out = os.path.join(self.build_lib, "motiondb", "_pb")
        os.makedirs(out, exist_ok=True)
        protoc = _tool("PROTOC", "protoc", "/usr/bin/protoc")
        plugin = _tool("GRPC_PYTHON_PLUGIN", "grpc_python_plugin", "/usr/bin/grpc_python_plugin")
        # The virtual path makes the grpc stub import motiondb._pb.motiondb_pb2.
        subprocess.check_call([
            protoc, "--proto_path=motiondb/_pb=" + PROTO_DIR,
            "--python_out=" + self.build_lib, "--grpc_out=" + self.build_lib,
            "--plugin=protoc-gen-grpc=" + plugin, "motiondb/_pb/motiondb.proto"])
        with open(os.path.join(out, "__init__.py"), "w") as f:
            f.write('"""Generated from proto/motiondb.proto at install time."""\n')


setup(cmdclass={"build_py": BuildPyWithStubs})
