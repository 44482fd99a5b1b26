#!/usr/bin/env bash
# Set everything up and run the main job on the built-in default scenario.
# Until the league exists, the main job is the arena demo: drive tests of scripted egos
# through honest traffic, a table of outcomes, and where the per-episode records went.
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/setup_venv.sh
exec .venv/bin/python -m egos.demo "$@"
