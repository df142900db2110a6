#!/usr/bin/env bash
# Create (if missing) and fill the project's virtual environment, then install vibro_ros
# into it in editable mode. Idempotent: a stamp keyed on a hash of the requirement and
# packaging files makes a second run return at once when nothing changed.
#
#   scripts/bootstrap.sh            # uses ./.venv (or $VIBRO_VENV)
#   VIBRO_FORCE_BOOTSTRAP=1 scripts/bootstrap.sh   # reinstall even if the stamp matches
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="${VIBRO_VENV:-$ROOT/.venv}"
PYTHON="${PYTHON:-python3}"
PIP_VERSION="26.3"   # same pip everywhere: a fresh venv's bundled pip depends on the Python
STAMP="$VENV/.vibro_bootstrap.stamp"

if [[ ! -x "$VENV/bin/python" ]]; then
    echo "bootstrap: creating virtual environment $VENV with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv "$VENV"
fi

# What the install depends on: the requirement files, the packaging files, the interpreter.
want="$(cat requirements.txt requirements-dev.txt setup.py setup.cfg package.xml \
        examples/vibro_examples/setup.py examples/vibro_examples/package.xml \
        <(echo "$PIP_VERSION") <("$VENV/bin/python" -c 'import sys; print(sys.version)') \
        | sha256sum | cut -d' ' -f1)"
if [[ -z "${VIBRO_FORCE_BOOTSTRAP:-}" && -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]]; then
    exit 0
fi

echo "bootstrap: installing requirements-dev.txt and vibro_ros (editable) into $VENV"
rm -f "$STAMP"
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check)
"${PIP[@]}" install --quiet "pip==$PIP_VERSION"
"${PIP[@]}" install --quiet -r requirements-dev.txt
"${PIP[@]}" install --quiet --no-deps -e .
# The example package (docs/testing.md) is installed like a user's colcon-built package.
"${PIP[@]}" install --quiet --no-deps -e examples/vibro_examples
"$VENV/bin/python" -c 'import rclpy, numpy, scipy, yaml, mcap, vibro_ros, vibro_examples' \
    || { echo "bootstrap: the environment in $VENV does not import" >&2; exit 1; }
echo "$want" > "$STAMP"
echo "bootstrap: done"
