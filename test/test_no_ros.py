"""The model and the headless tools run without ROS: importing them, and running each tool's
work end to end, never imports rclpy (checked in a fresh interpreter, where nothing else has
imported it)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Every module of the model and of the headless command-line tools.
HEADLESS = (
    "vibro_ros.model.params", "vibro_ros.model.state", "vibro_ros.model.geometry",
    "vibro_ros.model.physics", "vibro_ros.model.events", "vibro_ros.model.kernel",
    "vibro_ros.model.layout", "vibro_ros.model.lanes", "vibro_ros.model.jit",
    "vibro_ros.model.analysis", "vibro_ros.model.stepper", "vibro_ros.validate_regimes",
    "vibro_ros.model.batch", "vibro_ros.model.reference", "vibro_ros.model.simulate",
    "vibro_ros.model.motion_check", "vibro_ros.config", "vibro_ros.analyze", "vibro_ros.run",
    "vibro_ros.validate", "vibro_ros.sweep", "vibro_ros.optimize", "vibro_ros.explore",
    "vibro_ros.crosscheck",
)

CHECK = '''
import json, sys
from pathlib import Path
import importlib
for name in {modules!r}:
    importlib.import_module(name)
from vibro_ros import analyze, run
from vibro_ros.config import load_scenario
from vibro_ros.model.batch import BatchStepper
root = Path({root!r})
params = load_scenario(root / "config" / "default.yaml").params
BatchStepper([params, params]).run(0.3, 0.1)
analyze.main([str(root / "config" / "default.yaml")])
run.main([str(root / "config" / "default.yaml"), "--duration", "0.2", "--json"])
ros = sorted(m for m in sys.modules if m == "rclpy" or m.startswith(("rclpy.", "rosidl", "rcl_")))
print(json.dumps(ros))
'''


def test_model_and_headless_tools_never_import_rclpy(tmp_path):
    script = tmp_path / "check.py"
    script.write_text(CHECK.format(modules=HEADLESS, root=str(ROOT)))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
