"""Packaging for vibro_ros: an ament_python package that also installs with plain pip.

``colcon build`` puts the console scripts in ``lib/vibro_ros`` (see setup.cfg) so that
``ros2 run vibro_ros sim`` finds them; ``pip install -e .`` puts them on the venv's PATH.
"""

from glob import glob

from setuptools import find_packages, setup

package_name = "vibro_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # PEP 561: the package ships its inline type hints (type checkers read them from an
    # unzipped install, hence zip_safe=False).
    package_data={package_name: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/foxglove", glob("config/foxglove/*")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    python_requires=">=3.10",
    # Runtime libraries come from package.xml (rosdep) or requirements.txt (pip), as in ros2/examples.
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="vibro_ros maintainers",
    maintainer_email="maintainers@vibro-ros.invalid",
    description="ROS 2 simulator of a vibration-driven robot's suspension, run as a virtual device",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim = vibro_ros.ros.sim_node:main",
            "drive = vibro_ros.ros.drive_node:main",
            "fleet = vibro_ros.ros.fleet:main",
            "speed_controller = vibro_ros.ros.speed_controller:main",
            "record = vibro_ros.recording.record_node:main",
            "play = vibro_ros.recording.play:main",
            "recover = vibro_ros.recording.recover:main",
            "vibro-analyze = vibro_ros.analyze:main",
            "vibro-run = vibro_ros.run:main",
            "vibro-validate = vibro_ros.validate:main",
            "vibro-sweep = vibro_ros.sweep:main",
            "vibro-optimize = vibro_ros.optimize:main",
            "vibro-explore = vibro_ros.explore:main",
            "vibro-speed-map = vibro_ros.control.cli:main",
            "vibro-crosscheck = vibro_ros.crosscheck:main",
            "vibro-robustness = vibro_ros.robustness.cli:main",
        ],
        # The test harness's fixtures (vibro_ros.testing); inert until a test asks for one.
        "pytest11": ["vibro_ros = vibro_ros.testing.plugin"],
    },
)
