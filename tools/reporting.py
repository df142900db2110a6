"""Generated documents: sections owned by one script each, and the machine they ran on.

Several scripts write into the same Markdown file (docs/performance.md, docs/validation.md);
each owns the text between ``<!-- name:begin -->`` and ``<!-- name:end -->`` and leaves the
rest alone, so no script overwrites another's measured figures.
"""

from __future__ import annotations

import os
import platform
import re
import sys
from importlib import metadata
from pathlib import Path

SECTION = r"<!-- {name}:begin -->.*?<!-- {name}:end -->"


def write_section(path: str | Path, name: str, body: str, *, title: str = "# Performance") -> None:
    """Replace (or append) section ``name`` of ``path`` with ``body``."""
    path = Path(path)
    block = f"<!-- {name}:begin -->\n{body.rstrip()}\n<!-- {name}:end -->"
    text = path.read_text() if path.exists() else f"{title}\n\n"
    pattern = SECTION.format(name=re.escape(name))
    if re.search(pattern, text, flags=re.S):
        text = re.sub(pattern, lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def keep_sections(old: str, new: str) -> str:
    """``new`` with every marked section that ``old`` has carried over from ``old``."""
    for match in re.finditer(r"<!-- (\w+):begin -->.*?<!-- \1:end -->", old, flags=re.S):
        pattern = SECTION.format(name=re.escape(match.group(1)))
        new = re.sub(pattern, lambda _, m=match: m.group(0), new, flags=re.S)
    return new


def machine_info(packages: tuple[str, ...] = ("numpy", "scipy")) -> str:
    """One line naming the CPU, cores, OS, Python and the given package versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = []
    for name in packages:
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} (not installed)")
    return (f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
            f"Python {sys.version.split()[0]}, " + ", ".join(versions))
