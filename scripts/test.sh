#!/usr/bin/env bash
# Create (or reuse) .venv with the test extras and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh "dev,ompl,ray"
exec .venv/bin/python -m pytest -q "$@"
