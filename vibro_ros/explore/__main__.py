import sys

from vibro_ros.explore.cli import main

sys.exit(main())
