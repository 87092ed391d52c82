"""Every executable of the workspace starts through manipulator_common.entry (the signal policy
before the heavy imports), and every entry there is a console script of the package it names.
"""

from __future__ import annotations

import re
from pathlib import Path

from manipulator_common.entry import EXECUTABLES

SRC = Path(__file__).resolve().parents[2]


def console_scripts() -> dict:
    out = {}
    for setup in SRC.glob("*/setup.py"):
        for m in re.finditer(r'"([\w.-]+)\s*=\s*([\w.]+:[\w.]+)"', setup.read_text()):
            out[m.group(1)] = (setup.parent.name, m.group(2))
    return out


def test_every_console_script_goes_through_the_launcher():
    scripts = console_scripts()
    assert scripts, "no console scripts found"
    for exe, (pkg, target) in scripts.items():
        assert target == f"manipulator_common.entry:{exe}", (pkg, exe, target)


def test_every_launcher_entry_is_a_console_script_of_its_package():
    scripts = console_scripts()
    assert set(EXECUTABLES) == set(scripts)
    for exe, module in EXECUTABLES.items():
        pkg = scripts[exe][0]
        assert module.split(".")[0] == pkg, (exe, module, pkg)
        assert (SRC / pkg / (module.replace(".", "/") + ".py")).is_file(), module
