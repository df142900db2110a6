"""``python -m vibro_ros.sweep`` = ``vibro-sweep``."""

import sys

from vibro_ros.sweep.cli import main

sys.exit(main())
