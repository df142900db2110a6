"""``python -m vibro_ros.explore``: the same as ``vibro-explore``."""

import sys

from vibro_ros.explore.cli import main

sys.exit(main())
