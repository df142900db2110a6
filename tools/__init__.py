"""The repository's doc-writing scripts: not part of the installed package.

Each one computes with the installed ``vibro_ros`` and writes a marked section of a Markdown
file under docs/ (``<!-- name:begin -->`` ... ``<!-- name:end -->``, vibro_ros's section
format: tools/reporting.py). Run them from the repository root as ``python -m tools.NAME``:
without ``--write`` they print the section, with it they replace the section in its file.
test/test_docs_current.py checks that the quick ones still print what the docs hold.
"""
