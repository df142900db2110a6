"""The two hostile-input campaigns, rerunnable: every attack against the
installed executables, from other processes, over DDS on loopback only; prints a table and,
with ``--write``, puts it into docs/reliability.md.

    .venv/bin/python scripts/campaign.py [--only 3,5,22.1] [--write docs/reliability.md]

Each attack is a function returning :class:`Outcome` rows, with an id: the first campaign's
(15.n) in scripts/campaign_sim.py (the sim and drive) and scripts/campaign_tools.py (bags and
headless tools), the second's (22.n) in scripts/campaign_messages.py (bytes from outside, actuators) and
scripts/campaign_bounds.py (requests from outside, tools), and what they share (the domain, the
processes, the rows) in scripts/campaign_core.py; the verdict is computed from
what was observed. The run is bounded (a few minutes on 2 cores):
every process has a timeout and is killed at the end. DDS: ROS_AUTOMATIC_DISCOVERY_RANGE=
LOCALHOST and a ROS_DOMAIN_ID of the campaign's own; nothing is sent beyond loopback.
"""

from __future__ import annotations

import argparse
import faulthandler
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import campaign_bounds  # noqa: E402  (campaign_core, imported first by each, sets the environment)
import campaign_messages  # noqa: E402
import campaign_sim  # noqa: E402
import campaign_tools  # noqa: E402
from campaign_core import DOMAIN_ID, Outcome, Procs  # noqa: E402


def markdown(outcomes: list[Outcome], seconds: float) -> str:
    held = sum(o.held for o in outcomes)
    missed = sorted({o.label for o in outcomes if not o.held})
    rows = "\n".join(f"| {o.label} | {o.attack} | {o.expected} | {o.observed.replace('|', '/')} "
                     f"| {'holds' if o.held else 'FAILS'} |" for o in outcomes)
    verdict = (f"All {len(outcomes)} attacks hold." if not missed else
               f"{held} of {len(outcomes)} attacks hold; {', '.join(missed)} fail.")
    return (f"{verdict} Campaign run: {seconds:.0f} s wall, ROS domain {DOMAIN_ID}, loopback "
            "only (`scripts/campaign.py`).\n\n"
            "| id | attack | must | observed | verdict |\n|---|---|---|---|---|\n" + rows + "\n")


def write_section(path: Path, text: str) -> None:
    start, end = "<!-- campaign:start -->", "<!-- campaign:end -->"
    doc = path.read_text() if path.is_file() else ""
    if start in doc and end in doc:
        head, rest = doc.split(start, 1)
        doc = head + start + "\n" + text + rest[rest.index(end):]
    else:
        doc += f"\n{start}\n{text}{end}\n"
    path.write_text(doc)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="",
                        help="comma-separated attack ids to run, as in the table: 15.3 (or 3), 22.1")
    parser.add_argument("--write", type=Path, help="markdown file to put the table into")
    parser.add_argument("--seed", type=int, default=15, help="seed of the random moments")
    args = parser.parse_args(argv)
    faulthandler.enable()    # a crash of the campaign itself says where

    attacks = ([(f"15.{item}", attack) for item, attack in
                sorted(campaign_sim.ATTACKS + campaign_tools.ATTACKS, key=lambda a: a[0])]
               + [(f"22.{item}", attack) for item, attack in
                  sorted(campaign_messages.ATTACKS + campaign_bounds.ATTACKS, key=lambda a: a[0])])
    only = {i.strip() if "." in i else f"15.{i.strip()}" for i in args.only.split(",") if i.strip()}
    done = set()
    rng = random.Random(args.seed)
    outcomes: list[Outcome] = []
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="vibro_campaign_") as tmp:
        procs = Procs(Path(tmp))
        try:
            for item, attack in attacks:
                if (only and item not in only) or attack in done:
                    continue          # (one function may cover two ids: 15.19 and 15.20)
                done.add(attack)
                try:
                    got = attack(procs, rng)
                except Exception as exc:  # an attack that breaks is itself a finding
                    issue, number = (int(x) for x in item.split("."))
                    got = [Outcome(number, f"(campaign step {attack.__name__})", "runs",
                                   f"{type(exc).__name__}: {exc}"[:150], False, issue)]
                for outcome in got:
                    outcomes.append(outcome)
                    print(f"{outcome.label:>5} {'holds' if outcome.held else 'FAILS':5} "
                          f"{outcome.attack}: {outcome.observed}", flush=True)
        finally:
            procs.close()
    text = markdown(outcomes, time.monotonic() - start)
    print("\n" + text)
    if args.write:
        write_section(args.write, text)
    return 0 if all(o.held for o in outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
