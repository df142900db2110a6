"""python -m vibro_ros.control: regenerate the model-side sections of docs/speed_control.md."""

import sys

from vibro_ros.control.report import main

sys.exit(main())
