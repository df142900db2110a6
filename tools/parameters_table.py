"""docs/ros_interface.md's parameter table, made from the sim's ranges and defaults.

``python -m tools.parameters_table`` prints the section; ``--write`` replaces it in
docs/ros_interface.md. The rows come from ``vibro_ros.ros.parameters.parameter_ranges()``
(the model's SCALAR_RANGES and EXCITATION_RANGES, the settings' SETTING_INFO: the same
table the node's descriptors are made from), the defaults from config/default.yaml (what the node
loads when it is given no params file).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from vibro_ros.config import CONSTRAINTS, Range, load_scenario
from vibro_ros.ros.parameters import is_runtime, parameter_ranges, scenario_defaults

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "ros_interface.md"
SECTION = "parameters"
FORCE_LIMITED = {"amplitude", "offset"}


def _number(value: float) -> str:
    if abs(value) == math.pi:
        return "-π" if value < 0 else "π"
    if abs(value) == math.pi / 3:
        return "-π/3" if value < 0 else "π/3"
    if math.isinf(value):
        return "-inf" if value < 0 else "inf"
    return f"{value:g}".replace("e+0", "e").replace("e+", "e")


def _range(name: str, allowed: Range | None) -> str:
    if allowed is None:
        field = name.rpartition(".")[2]
        if name.startswith("excitation.") and field in FORCE_LIMITED and name.count(".") == 2:
            return "\\|amplitude\\| + \\|offset\\| ≤ force limit"
        return ""
    low = "[" if allowed.lower_inclusive else "("
    high = "]" if allowed.upper_inclusive else ")"
    text = f"{low}{_number(allowed.lower)}, {_number(allowed.upper)}{high}"
    if allowed.integer:
        text = f"integer {text}"
    return text


def _default(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float) and value == math.pi / 4:
        return "π/4"
    if isinstance(value, float) and value == math.pi / 2:
        return "π/2"
    return repr(value)


def table() -> str:
    """The Markdown table: one row per sim parameter, in declaration order."""
    defaults = scenario_defaults(load_scenario(ROOT / "config" / "default.yaml"))
    rows = ["| parameter | default | range | change | description |",
            "|---|---:|---|---|---|"]
    for name, (what, allowed) in parameter_ranges().items():
        bounds = _range(name, allowed)
        constraint = CONSTRAINTS.get(name)
        if constraint:
            bounds = f"{bounds}, {constraint}" if bounds else constraint
        default = _default(defaults[name])
        if name == "frame_prefix":
            default = "the namespace + `/`"
        change = "run time" if is_runtime(name) else "read-only"
        what = what.replace("|", "\\|")
        rows.append(f"| `{name}` | {default} | {bounds} | {change} | {what} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    from tools.reporting import write_section
    parser = argparse.ArgumentParser(prog="python -m tools.parameters_table",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help=f"replace the section in {DOC}")
    args = parser.parse_args(argv)
    if args.write:
        write_section(DOC, SECTION, table())
        print(f"wrote {DOC.relative_to(ROOT)} ({SECTION})")
    else:
        print(table())
    return 0


if __name__ == "__main__":
    sys.exit(main())
