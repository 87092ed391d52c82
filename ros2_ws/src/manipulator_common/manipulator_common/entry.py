"""Console-script entry points: the signal policy first, then the executable's module.

Each package's ``setup.py`` points its executables here (``plant =
manipulator_common.entry:plant``). The launcher installs :mod:`manipulator_common.runtime`'s
handlers before it imports the executable's module (numpy, numba, rclpy: most of a second), so a
signal during those imports ends the start quietly once they are done; only the interpreter's own start and this
module's import come before the handlers (measured in ``docs/runtime.md``).
"""

from __future__ import annotations

import importlib

#: Every executable of the workspace: name -> the module whose ``main()`` it runs.
EXECUTABLES = {
    "plant": "manipulator_sim.plant_node",
    "generate_urdf": "manipulator_sim.urdf",
    "controller": "nn_pid_controller.controller_node",
    "tune": "cooa_tuner.tune",
    "episode_server": "cooa_tuner.episode_server",
    "evaluate": "cooa_tuner.evaluate",
    "record": "manipulator_recording.record",
    "replay": "manipulator_recording.replay",
    "foxglove_bridge": "manipulator_foxglove.bridge_node",
    "report": "cooa_study.report",
    "reproduce": "cooa_study.reproduce",
    "compare_optimizers": "cooa_study.compare_optimizers",
    "confirm": "cooa_study.confirm",
    "confirm_report": "cooa_study.confirm_report",
    "compare_rules": "cooa_study.compare_rules",
}


def launch(module: str) -> int:
    """Install the signal policy, import ``module`` and return its ``main()``'s exit code."""
    from .runtime import install

    stop = install()
    mod = importlib.import_module(module)
    if stop:  # a signal during the imports
        return 0
    return mod.main()


def __getattr__(name: str):
    if name in EXECUTABLES:
        module = EXECUTABLES[name]
        return lambda: launch(module)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
