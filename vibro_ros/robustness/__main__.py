"""``python -m vibro_ros.robustness``."""

from vibro_ros.robustness.cli import main

raise SystemExit(main())
