#!/usr/bin/env bash
# Open the analysis notebooks (notebooks/) in JupyterLab, installing it into .venv on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/jupyter-lab ]; then
    .venv/bin/python -m pip install --quiet -e ".[test,notebooks]"
fi
exec .venv/bin/jupyter-lab notebooks/ "$@"
