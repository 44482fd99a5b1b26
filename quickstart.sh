#!/usr/bin/env bash
# Set everything up and run the main job on the built-in default scenario: a small league
# (configs/league_small.json: 3 generations of the ego and a learned attacker training in turn
# on 2 Ray rollout workers, a few minutes on 2 cores), then print where its results are.
# Options go to `python -m league train`, e.g. `bash quickstart.sh --workers 0` (no Ray).
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/setup_venv.sh
exec .venv/bin/python -m league train --config configs/league_small.json "$@"
