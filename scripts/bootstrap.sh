#!/usr/bin/env bash
# Create (if missing) and fill the project's virtual environment, install vibro_ros into it
# in editable mode, and build tf2_msgs and simulation_interfaces into it where none is
# installed (the PyPI wheels have neither; interfaces/tf2_msgs and interfaces/simulation_interfaces,
# built with colcon from the rosidl generator wheels; needs a C/C++ compiler, CMake and the
# Python headers). Idempotent: stamps keyed on hashes of the requirement, packaging and
# interface files make a second run return at once when nothing changed.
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
TF2_STAMP="$VENV/.vibro_tf2_msgs.stamp"
SI_STAMP="$VENV/.vibro_simulation_interfaces.stamp"
# simulation_interfaces goes into a prefix of its own inside the venv, off LD_LIBRARY_PATH and
# after PYTHONPATH (a .pth file), so that a sourced ROS install's package takes precedence and
# never loads one of its libraries (interfaces/simulation_interfaces/python/__init__.py).
SI_PREFIX="$VENV/opt/vibro_simulation_interfaces"

if [[ ! -x "$VENV/bin/python" ]]; then
    echo "bootstrap: creating virtual environment $VENV with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv "$VENV"
fi

# What the install depends on: the requirement files, the packaging files, the interpreter,
# and this work tree (the editable install points into it: a venv outside the tree, as CI's
# Python 3.12 one in ~/.cache, bootstrapped from another clone would run that clone's code).
want="$(cat requirements.txt requirements-dev.txt requirements-build.txt setup.py setup.cfg \
        package.xml examples/vibro_examples/setup.py examples/vibro_examples/package.xml \
        <(echo "$PIP_VERSION") <(echo "$ROOT") \
        <("$VENV/bin/python" -c 'import sys; print(sys.version)') | sha256sum | cut -d' ' -f1)"
# What the tf2_msgs build depends on: its sources, the generators, the interpreter (so that a
# change of the other requirements does not rebuild it).
tf2_want="$(cat requirements-build.txt interfaces/tf2_msgs/package.xml \
            interfaces/tf2_msgs/CMakeLists.txt interfaces/tf2_msgs/msg/*.msg \
            <("$VENV/bin/python" -c 'import sys; print(sys.version)') | sha256sum | cut -d' ' -f1)"
si_want="$(cat requirements-build.txt $(find interfaces/simulation_interfaces -type f | sort) \
           <("$VENV/bin/python" -c 'import sys; print(sys.version)') | sha256sum | cut -d' ' -f1)"
if [[ -z "${VIBRO_FORCE_BOOTSTRAP:-}" && -f "$STAMP" && "$(cat "$STAMP")" == "$want"
      && -f "$TF2_STAMP" && "$(cat "$TF2_STAMP")" == "$tf2_want"
      && -f "$SI_STAMP" && "$(cat "$SI_STAMP")" == "$si_want" ]]; then
    exit 0
fi

if [[ -n "${VIBRO_FORCE_BOOTSTRAP:-}" || ! -f "$STAMP" || "$(cat "$STAMP")" != "$want" ]]; then
    echo "bootstrap: installing requirements-dev.txt and vibro_ros (editable) into $VENV"
    rm -f "$STAMP"
    PIP=("$VENV/bin/python" -m pip --disable-pip-version-check)
    "${PIP[@]}" install --quiet "pip==$PIP_VERSION"
    "${PIP[@]}" install --quiet -r requirements-dev.txt
    "${PIP[@]}" install --quiet --no-deps -e .
    # The example package (docs/testing.md), installed as a user's colcon build would be.
    "${PIP[@]}" install --quiet --no-deps -e examples/vibro_examples
    "$VENV/bin/python" -c 'import rclpy, numpy, scipy, yaml, mcap, vibro_ros, vibro_examples' \
        || { echo "bootstrap: the environment in $VENV does not import" >&2; exit 1; }
    echo "$want" > "$STAMP"
fi

# build_interfaces PACKAGE INSTALL_BASE: colcon-build interfaces/PACKAGE into INSTALL_BASE.
build_interfaces() {
    local package="$1" base="$2"
    for tool in cc c++ cmake; do
        command -v "$tool" >/dev/null || { echo "bootstrap: building $package needs $tool" \
            "(a C/C++ compiler and CMake: e.g. apt-get install build-essential cmake)" >&2; exit 1; }
    done
    local work="$VENV/.vibro_interfaces/$package"
    rm -rf "$work"
    mkdir -p "$work/src"
    # COLCON_IGNORE keeps it out of the workspace builds of this repository: copy without it.
    cp -r "interfaces/$package" "$work/src/$package"
    rm "$work/src/$package/COLCON_IGNORE"
    local log="$work/build.log"
    if ! (cd "$work" && PATH="$VENV/bin:$PATH" AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" \
            "$VENV/bin/colcon" --log-base "$work/log" build --merge-install \
            --base-paths src --build-base "$work/build" --install-base "$base" \
            --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF \
            >"$log" 2>&1); then
        echo "bootstrap: building $package failed (it needs a C/C++ compiler, CMake and the" \
             "Python headers); the log, $log, ends:" >&2
        tail -n 30 "$log" >&2
        exit 1
    fi
}

# installed_outside PYTHON_MODULE: the module's file when one outside the venv imports (a
# sourced ROS 2), else nothing.
installed_outside() {
    local where
    where="$("$VENV/bin/python" -c "import $1, sys; print($1.__file__)" 2>/dev/null || true)"
    if [[ -n "$where" && "$where" != "$VENV"/* ]]; then echo "$where"; fi
}

# tf2_msgs: a system one (ROS 2 installed and sourced) is used as it is; otherwise build
# interfaces/tf2_msgs into the venv itself: its libraries land in $VENV/lib, which the ROS
# wheels' start-up hook (ros_wheels_bootstrapper) puts on LD_LIBRARY_PATH before Python runs,
# its Python package in site-packages, its share/ under AMENT_PREFIX_PATH=$VENV.
system_tf2="$(installed_outside tf2_msgs.msg)"
if [[ -z "${VIBRO_FORCE_BOOTSTRAP:-}" && -f "$TF2_STAMP" && "$(cat "$TF2_STAMP")" == "$tf2_want" ]]; then
    :   # built already from these sources
elif [[ -n "$system_tf2" ]]; then
    echo "bootstrap: using the installed tf2_msgs ($system_tf2), building none"
else
    echo "bootstrap: building tf2_msgs (interfaces/tf2_msgs) into $VENV with colcon"
    rm -f "$TF2_STAMP"
    build_interfaces tf2_msgs "$VENV"
    AMENT_PREFIX_PATH="$VENV" "$VENV/bin/python" -c 'from tf2_msgs.msg import TFMessage' \
        || { echo "bootstrap: the tf2_msgs built into $VENV does not import" >&2; exit 1; }
fi
echo "$tf2_want" > "$TF2_STAMP"

# simulation_interfaces: the same, into $SI_PREFIX (see above), the interfaces the sim serves
# (the full package takes minutes to build); found through a .pth file.
SI_PTH="$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
SI_SITE="$SI_PREFIX/lib/$(basename "$(dirname "$SI_PTH")")/site-packages"
SI_PTH="$SI_PTH/vibro_simulation_interfaces.pth"
system_si="$(installed_outside simulation_interfaces.srv)"
if [[ -n "$system_si" && "$system_si" == "$SI_PREFIX"/* ]]; then system_si=""; fi
if [[ -z "${VIBRO_FORCE_BOOTSTRAP:-}" && -f "$SI_STAMP" && "$(cat "$SI_STAMP")" == "$si_want" ]]; then
    :
elif [[ -n "$system_si" ]]; then
    # No stamp: a later run without that ROS sourced builds the venv's own.
    echo "bootstrap: using the installed simulation_interfaces ($system_si), building none"
    echo "bootstrap: done"
    exit 0
else
    echo "bootstrap: building simulation_interfaces (interfaces/simulation_interfaces) into" \
         "$SI_PREFIX with colcon (about 1-3 minutes)"
    rm -f "$SI_STAMP" "$SI_PTH"
    rm -rf "$SI_PREFIX"
    build_interfaces simulation_interfaces "$SI_PREFIX"
    echo "$SI_SITE" > "$SI_PTH"
    "$VENV/bin/python" -c 'from simulation_interfaces.srv import StepSimulation as S; S.Request()' \
        || { echo "bootstrap: the simulation_interfaces built into $SI_PREFIX does not import" >&2
             exit 1; }
    # Without its own __init__.py the package imports, but no node can serve one of its types.
    cmp -s interfaces/simulation_interfaces/python/__init__.py \
           "$SI_SITE/simulation_interfaces/__init__.py" \
        || { echo "bootstrap: $SI_SITE/simulation_interfaces/__init__.py is not" \
                  "interfaces/simulation_interfaces/python/__init__.py (the install kept the" \
                  "generated one): no node could serve its services" >&2
             exit 1; }
fi
echo "$si_want" > "$SI_STAMP"
echo "bootstrap: done"
