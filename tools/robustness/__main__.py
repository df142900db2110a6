"""``python -m tools.robustness``: vibro-robustness, then its section of docs/validation.md.

``--write`` regenerates the section ``robustness`` of docs/validation.md (between its
markers); ``-o FILE`` writes it into FILE instead. Exit status as vibro-robustness.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tools.reporting import write_section
from tools.robustness.report import format_section
from vibro_ros.cli import add_output, add_write, checked_output, progress, tool_main
from vibro_ros.robustness import cli

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "validation.md"
SECTION = "robustness"


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m tools.robustness")
    add_output(parser, "Markdown file whose robustness section is written")
    add_write(parser, "docs/validation.md")
    args = parser.parse_args(argv)
    doc = checked_output(parser, args, DOC)
    result, soak, status = cli.run(args)
    if doc is not None:
        command = "python -m tools.robustness --write" + (f" --soak {args.soak:g}" if soak else "")
        write_section(doc, SECTION, format_section(result, soak, command),
                      title="# Validation of the vibro_ros model")
        progress(args)(f"wrote the {SECTION} section of {doc}")
    return status


if __name__ == "__main__":
    sys.exit(main())
