#!/usr/bin/env bash
# The Python package's tests: builds python/ into a virtual environment under target/ (kept warm
# between runs, as target/ is) and runs python/tests with pytest (docs/python.md).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade './python[test]'
"$venv/bin/python" -m pytest -q python/tests
