"""Packaging of vibro_examples: an ament_python package (``colcon build``) that also
installs with ``pip install -e examples/vibro_examples``."""

from setuptools import find_packages, setup

package_name = "vibro_examples"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    # The test dependency colcon looks for: without it `colcon test` runs no test at all and
    # reports success (pytest and the vibro_ros harness come with vibro_ros, package.xml).
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="vibro_ros maintainers",
    maintainer_email="maintainers@vibro-ros.invalid",
    description="Example nodes tested against the vibro_ros virtual robot",
    license="Apache-2.0",
    entry_points={"console_scripts": ["pusher = vibro_examples.pusher:main"]},
)
