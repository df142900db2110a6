"""``python -m tools.crosscheck``: vibro-crosscheck, then its section of docs/validation.md.

With ``--write`` the section ``crosscheck`` of docs/validation.md (between its markers; the
rest of the file belongs to vibro-validate) and docs/img/crosscheck_default.png are
regenerated; ``-o FILE`` writes that section into FILE instead. Exit status as vibro-crosscheck.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tools.crosscheck.report import format_section, plot
from tools.reporting import write_section
from vibro_ros.cli import add_output, add_write, checked_output, progress, tool_main
from vibro_ros.crosscheck import cli

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "validation.md"
SECTION = "crosscheck"
IMAGE = "crosscheck_default.png"


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = cli.parser("python -m tools.crosscheck")
    add_output(parser, "Markdown file whose crosscheck section is written (its figure in img/ "
                       "beside it)")
    add_write(parser, "docs/validation.md")
    args = parser.parse_args(argv)
    doc = checked_output(parser, args, DOC)
    results = cli.run(args)
    if doc is not None:
        img = doc.parent / "img" / IMAGE
        name = plot(results, img)
        write_section(doc, SECTION, format_section(results, f"img/{name}" if name else None),
                      title="# Validation of the vibro_ros model")
        progress(args)(f"wrote the {SECTION} section of {doc}" + (f" and {img}" if name else ""))
    return cli.status(results)


if __name__ == "__main__":
    sys.exit(main())
