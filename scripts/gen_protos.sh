#!/usr/bin/env bash
# Regenerate src/catpose/data/proto/*_pb2.py from the .proto files next to them.
# Usage: scripts/gen_protos.sh   (from anywhere; needs grpcio-tools in .venv)
# The generated modules import each other package-relatively ("from . import x_pb2"),
# so they work wherever catpose is installed.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
python="${PYTHON:-$root/.venv/bin/python}"
cd "$root/src"
protos=(catpose/data/proto/*.proto)
"$python" -m grpc_tools.protoc -I . --python_out=. --pyi_out=. "${protos[@]}"
for f in catpose/data/proto/*_pb2.py catpose/data/proto/*_pb2.pyi; do
  sed -i -E 's/^from catpose\.data\.proto import ([a-z_0-9]+_pb2)/from . import \1/' "$f"
done
echo "generated: $(ls catpose/data/proto/*_pb2.py | xargs -n1 basename | tr '\n' ' ')"
