#!/bin/bash
# Fills .whl/ for the device machine: the shared tool's wheels, less any version of a package
# that differs from the one installed in this checkout's environment. The shared tool downloads
# without pins, so .whl/ can hold two versions of one package (mujoco_mjx 3.17.0 and 4.1.0, and
# trimesh 5.2.4 and 5.2.5, in session 12); `pip install --target` then installs nothing at all.
set -euo pipefail
bash ../shared/tools/device-wheels.sh > /dev/null
python3 - <<'PY'
import importlib.metadata as md
import pathlib
import re

for wheel in sorted(pathlib.Path(".whl").glob("*.whl")):
    name, version = wheel.name.split("-")[:2]
    try:
        installed = md.version(name)
    except md.PackageNotFoundError:
        continue  # not installed here: keep the one the tool chose
    if re.sub(r"[-_.]+", "-", version) != re.sub(r"[-_.]+", "-", installed):
        print(f"dropping {wheel.name}: this checkout uses {name} {installed}")
        wheel.unlink()
PY
ls -1 .whl
