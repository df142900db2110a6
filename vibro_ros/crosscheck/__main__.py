"""``python -m vibro_ros.crosscheck``: see :mod:`vibro_ros.crosscheck.cli`."""

import sys

from vibro_ros.crosscheck.cli import main

sys.exit(main())
