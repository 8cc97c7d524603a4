#!/usr/bin/env bash
# Create (or reuse) .venv, install relotamp and run the main job on the example task:
# validate it, plan it (the plan is verified), write the plan, its trajectory and its
# self-contained HTML view (Meshcat: room, paths, animation; opens offline) to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh
.venv/bin/relotamp validate examples/tasks/three_blocks.yaml
exec .venv/bin/relotamp plan examples/tasks/three_blocks.yaml -o out/plan.json --trajectory out/trajectory.csv --html out/plan.html --force
