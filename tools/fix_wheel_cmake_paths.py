"""Rewrite the wheel builder's Python paths in the ROS wheels' exported CMake files.

The ros-jazzy-* wheels export CMake targets that point at
/opt/python/<tag>/include/pythonX.Y and .../site-packages/numpy/_core/include of the machine that
built them. Replace both with this interpreter's include dir and numpy.get_include().
Idempotent: files already fixed are left alone. Usage: python fix_wheel_cmake_paths.py VENV
"""
import re
import sys
import sysconfig
from pathlib import Path

import numpy


def main(venv: str) -> int:
    share = Path(venv) / "share"
    inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    # /opt/python/cp311-cp311/include/python3.11 and .../lib/python3.11/site-packages/numpy/_core/include
    pat_np = re.compile(r"/opt/python/cp\d+-cp\d+t?/lib/python3\.\d+t?/site-packages/numpy/_core/include")
    pat_inc = re.compile(r"/opt/python/cp\d+-cp\d+t?/include/python3\.\d+t?")
    changed = 0
    for f in share.glob("*/cmake/*.cmake"):
        text = f.read_text()
        if "/opt/python/" not in text:
            continue
        new = pat_inc.sub(inc, pat_np.sub(np_inc, text))
        if new != text:
            f.write_text(new)
            changed += 1
    print(f"[setup] fixed wheel CMake paths in {changed} file(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
