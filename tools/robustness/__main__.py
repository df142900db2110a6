"""``python -m tools.robustness``: vibro-robustness, then its section of docs/validation.md.

``--write`` regenerates the section ``robustness`` of docs/validation.md (between its
markers); ``-o FILE`` writes it into FILE instead. Exit status as vibro-robustness.
"""

from __future__ import annotations

import sys
from pathlib import Path

from vibro_ros.reporting import write_section
from tools.robustness.report import format_section
from vibro_ros.cli import add_output, check_writable, progress, tool_main
from vibro_ros.robustness import cli

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "validation.md"
SECTION = "robustness"


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m tools.robustness")
    add_output(parser, "Markdown file whose robustness section is written")
    parser.add_argument("--write", action="store_true",
                        help="regenerate the robustness section of docs/validation.md")
    args = parser.parse_args(argv)
    if args.write and args.output:
        parser.error("give --write or --output, not both")
    doc = DOC if args.write else Path(args.output) if args.output else None
    result, soak, status = cli.run(
        args, check=lambda: doc is not None and check_writable(doc, "--output"))
    if doc is not None:
        command = "python -m tools.robustness --write" + (f" --soak {args.soak:g}" if soak else "")
        write_section(doc, SECTION, format_section(result, soak, command),
                      title="# Validation of the vibro_ros model")
        progress(args)(f"wrote the {SECTION} section of {doc}")
    return status


if __name__ == "__main__":
    sys.exit(main())
