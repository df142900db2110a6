"""simulation_interfaces as vibro_ros's scripts/bootstrap.sh builds it (the interfaces the sim
serves) where no simulation_interfaces is installed.

Its libraries lie in a directory of their own, off LD_LIBRARY_PATH, so that a sourced ROS
install's simulation_interfaces (earlier on sys.path, through PYTHONPATH) never loads one of
them. The Python extensions find them through their RUNPATH. rosidl's type support dispatch
opens the rmw's type support library by its bare name, which the dynamic linker resolves to a
library already loaded under that name: so importing this build loads them by their paths.
"""

import ctypes as _ctypes
import os as _os

_LIB = _os.path.normpath(_os.path.join(_os.path.dirname(__file__), "..", "..", ".."))
for _kind in ("rosidl_typesupport_fastrtps_c", "rosidl_typesupport_introspection_c"):
    _path = _os.path.join(_LIB, f"libsimulation_interfaces__{_kind}.so")
    if _os.path.exists(_path):
        _ctypes.CDLL(_path)
