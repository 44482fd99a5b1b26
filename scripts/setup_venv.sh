#!/usr/bin/env bash
# Create (or update) the project's virtual environment in .venv and install the project into it.
# Used by quickstart.sh and by CI, so that both install exactly as the README says.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e ".[test]"
