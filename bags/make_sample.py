"""Rewrite the sample log bags/default_10s: 10 s of the default scenario (see
vibro_ros/recording/sample.py). ``python bags/make_sample.py [OUT] [--seconds S]``."""

import sys

from vibro_ros.recording.sample import main

if __name__ == "__main__":
    sys.exit(main())
