"""``python -m vibro_ros.fit``: the same as ``vibro-fit``."""

import sys

from vibro_ros.fit.cli import main

sys.exit(main())
