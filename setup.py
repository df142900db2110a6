"""Packaging for vibro_ros: an ament_python package that also installs with plain pip.

The ROS executables have two names. ``pip install`` (editable or not) puts them on the
venv's PATH as ``vibro-sim``, ``vibro-drive``, ... (a bare ``play`` or ``record`` would shadow
other programs, SoX's ``play`` for one). ``colcon build`` runs ``setup.py install`` (or
``develop``), which setup.cfg sends to ``lib/vibro_ros``, where ``ros2 run vibro_ros sim``
looks: there the same entry points are written under their ROS names (``sim``, ``drive``,
``speed_controller``, ...). The other tools are ``vibro-*`` in both places.
"""

from glob import glob

from setuptools import find_packages, setup
from setuptools.command.develop import develop
from setuptools.command.install_scripts import install_scripts

package_name = "vibro_ros"

# ROS name (lib/vibro_ros, for `ros2 run vibro_ros NAME`) -> entry point; on PATH the
# program is `vibro-NAME` with "_" as "-".
ROS_EXECUTABLES = {
    "sim": "vibro_ros.ros.sim_node:main",
    "drive": "vibro_ros.ros.drive_node:main",
    "fleet": "vibro_ros.ros.fleet:main",
    "speed_controller": "vibro_ros.ros.speed_controller:main",
    "record": "vibro_ros.recording.record_node:main",
    "play": "vibro_ros.recording.play:main",
    "recover": "vibro_ros.recording.recover:main",
}
TOOLS = {
    "vibro-analyze": "vibro_ros.analyze:main",
    "vibro-run": "vibro_ros.run:main",
    "vibro-validate": "vibro_ros.validate:main",
    "vibro-sweep": "vibro_ros.sweep:main",
    "vibro-optimize": "vibro_ros.optimize:main",
    "vibro-explore": "vibro_ros.explore:main",
    "vibro-speed-map": "vibro_ros.control.cli:main",
    "vibro-crosscheck": "vibro_ros.crosscheck:main",
    "vibro-robustness": "vibro_ros.robustness.cli:main",
    "vibro-fit": "vibro_ros.fit.cli:main",
}
PATH_NAME = {name: "vibro-" + name.replace("_", "-") for name in ROS_EXECUTABLES}
ROS_NAME = {path: name for name, path in PATH_NAME.items()}


class _RosNames:
    """Writes the ROS executables' scripts under their ROS names. Only the script-writing
    commands of ``setup.py install``/``develop`` (colcon's) reach it: pip's wheels carry no
    scripts, pip writes them itself from the entry points, under the ``vibro-`` names. The
    script's body loads the entry point by its ``vibro-`` name, which stays in the metadata."""

    def write_script(self, script_name, *args, **kwargs):
        return super().write_script(ROS_NAME.get(script_name, script_name), *args, **kwargs)


class InstallScripts(_RosNames, install_scripts):
    pass


class Develop(_RosNames, develop):
    pass


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "tools", "tools.*"]),   # tools/: doc writers, run from the checkout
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
    cmdclass={"install_scripts": InstallScripts, "develop": Develop},
    entry_points={
        "console_scripts": [f"{PATH_NAME[name]} = {target}" for name, target in ROS_EXECUTABLES.items()]
        + [f"{name} = {target}" for name, target in TOOLS.items()],
        # The test harness's fixtures (vibro_ros.testing); inert until a test asks for one.
        "pytest11": ["vibro_ros = vibro_ros.testing.plugin"],
    },
)
