"""``python -m tools.control``: the model-side section of docs/speed_control.md."""

import sys

from tools.control.report import main

sys.exit(main())
