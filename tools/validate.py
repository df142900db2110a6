"""``python -m tools.validate`` (``make validate``): docs/validation.md from vibro-validate.

Prints the report; ``--write`` regenerates docs/validation.md and docs/img/validation_*.png,
``-o FILE`` writes it elsewhere. Either way the sections other scripts own (between
``<!-- name:begin -->`` and ``<!-- name:end -->``: the MuJoCo cross-check, the robustness
campaign) are kept as the target file has them.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from vibro_ros import validate
from vibro_ros.cli import add_output, add_write, checked_output, progress, tool_main, tool_parser
from tools.reporting import keep_sections

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "validation.md"


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = tool_parser("python -m tools.validate", __doc__.split("\n\n")[0])
    add_output(parser, "write the report to FILE (its plots go into img/ beside it)")
    add_write(parser, "docs/validation.md (and docs/img/)")
    args = parser.parse_args(argv)
    out = checked_output(parser, args, DOC)
    with tempfile.TemporaryDirectory() as scratch:   # print only: the plots go nowhere
        text = validate.report((out.parent if out is not None else Path(scratch)) / "img")
    if out is None:
        sys.stdout.write(text)
        return 0
    old = out.read_text() if out.exists() else ""
    out.write_text(keep_sections(old, text))
    progress(args)(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
