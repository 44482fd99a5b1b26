#!/usr/bin/env bash
# Open the analysis notebooks (notebooks/) in JupyterLab, installing it into .venv on first use.
# Options go to jupyter-lab, e.g. --no-browser --port 8899 (and --allow-root when run as root).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/jupyter-lab ]; then
    .venv/bin/python -m pip install --quiet -e ".[test,notebooks]"
fi
exec .venv/bin/jupyter-lab notebooks/ "$@"
