#!/usr/bin/env bash
# Create (or reuse) .venv, install relotamp and run the main job on the example task.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e .
.venv/bin/relotamp validate examples/tasks/three_blocks.yaml
exec .venv/bin/relotamp plan examples/tasks/three_blocks.yaml -o out/plan.json --trajectory out/trajectory.csv --force
