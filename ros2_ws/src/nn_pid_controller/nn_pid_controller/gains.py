"""Gains files (YAML): a controller's named parameters per joint, optional search-bound overrides.

Format::

    # free comments (save_gains writes the seed, the command, ... here)
    controller: nn_pipd
    header: {seed: 3, command: "..."}   # optional, free (mapping or string)
    joint1: {kp1: 8.0, ki: 0.0, ...}    # every parameter of the controller, by name
    joint2: {...}
    joint3: {...}
    bounds:                             # optional: overrides of the default search ranges
      kd: [0.0, 2.0]                    #   one parameter, all joints
      joint2.kp1: [0.0, 5.0]            #   one joint

:func:`load_gains` checks the controller name, the joints (exactly joint1..joint3), missing and extra
parameter names, that every value is a finite number, and the bounds; every problem is a
``ValueError`` whose message names the file and the field. The flat vector is joint-major, as
:meth:`~nn_pid_controller.controllers.ControllerSpec.full_names` (``joint1.kp1``, ...).

The example files shipped in ``config/`` are ``<controller>_default.yaml`` (:func:`default_gains_path`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from manipulator_sim.yaml_io import read_yaml

from .controllers import JOINTS, ControllerSpec, check_vector, get_spec

_TOP_KEYS = {"controller", "header", "bounds", *JOINTS}


@dataclass
class GainsFile:
    """A loaded gains file: the controller's name, the flat joint-major parameter vector, the spec,
    and metadata (``path``, ``header`` and the ``bounds`` overrides, or ``None``)."""

    controller: str
    vector: np.ndarray
    spec: ControllerSpec
    metadata: dict = field(default_factory=dict)

    def packed(self) -> np.ndarray:
        """The (3, P_MAX) parameter array the compiled step takes."""
        return self.spec.pack(self.vector)

    def bounds(self) -> np.ndarray:
        """(dim, 2) search bounds: the defaults with this file's overrides applied."""
        return self.spec.bounds(self.metadata.get("bounds"))

    def per_joint(self) -> dict:
        """``{joint: {name: value}}``."""
        n = self.spec.n_params
        return {j: dict(zip(self.spec.param_names, self.vector[i * n:(i + 1) * n].tolist()))
                for i, j in enumerate(JOINTS)}


def default_gains_path(controller: str) -> Path:
    """The packaged example gains file of a controller (``config/<controller>_default.yaml``)."""
    get_spec(controller)
    return Path(str(resources.files("nn_pid_controller").joinpath(f"config/{controller}_default.yaml")))


def _read_yaml(path, what: str) -> tuple:
    src = f"{what} '{path}'"
    data = read_yaml(path, src)
    if not isinstance(data, dict):
        raise ValueError(f"{src}: expected a mapping at the top level, got "
                         f"{type(data).__name__ if data is not None else 'an empty file'}")
    return data, src


def _number(val, where: str) -> float:
    """A finite float from a YAML value. Numeric strings are accepted because PyYAML (YAML 1.1)
    reads ``1e-3`` (no dot) as a string."""
    if isinstance(val, bool):
        raise ValueError(f"{where} must be a number, got {val!r}")
    if isinstance(val, (int, float)):
        x = float(val)
    elif isinstance(val, str):
        try:
            x = float(val)
        except ValueError:
            raise ValueError(f"{where} must be a number, got {val!r}") from None
    else:
        raise ValueError(f"{where} must be a number, got {val!r}")
    if not math.isfinite(x):
        raise ValueError(f"{where} must be finite, got {x}")
    return x


def _bounds_overrides(raw, spec: ControllerSpec | None, src: str) -> dict:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ValueError(f"{src}: 'bounds' must be a mapping of parameter name -> [lower, upper]")
    out = {}
    for key, val in raw.items():
        key = str(key)
        if not isinstance(val, (list, tuple)) or len(val) != 2:
            raise ValueError(f"{src}: bounds of '{key}' must be [lower, upper], got {val!r}")
        lo = _number(val[0], f"{src}: lower bound of '{key}'")
        hi = _number(val[1], f"{src}: upper bound of '{key}'")
        if lo > hi:
            raise ValueError(f"{src}: bounds of '{key}' must have lower <= upper, got [{lo}, {hi}]")
        out[key] = (lo, hi)
    if spec is not None:
        try:
            spec.bounds(out)
        except ValueError as exc:
            raise ValueError(f"{src}: {exc}") from None
    return out


def load_gains(path) -> GainsFile:
    """Load and validate a gains file (see the module docstring); ``ValueError`` on any problem."""
    data, src = _read_yaml(path, "gains file")
    if "controller" not in data:
        raise ValueError(f"{src}: missing field 'controller'")
    try:
        spec = get_spec(data["controller"])
    except ValueError as exc:
        raise ValueError(f"{src}: field 'controller': {exc}") from None
    extra = sorted(str(k) for k in set(data) - _TOP_KEYS)
    if extra:
        raise ValueError(f"{src}: unknown field(s) {extra} (allowed: controller, header, bounds, "
                         f"{', '.join(JOINTS)}; the arm has exactly {len(JOINTS)} joints)")
    missing_j = [j for j in JOINTS if j not in data]
    if missing_j:
        raise ValueError(f"{src}: missing joint(s) {missing_j}: a gains file has one parameter set per "
                         f"joint ({', '.join(JOINTS)})")
    vector = []
    for j in JOINTS:
        block = data[j]
        if not isinstance(block, dict):
            raise ValueError(f"{src}: '{j}' must be a mapping of parameter name -> value, got {block!r}")
        keys = {str(k) for k in block}
        missing = [n for n in spec.param_names if n not in keys]
        unknown = sorted(keys - set(spec.param_names))
        if missing or unknown:
            parts = []
            if missing:
                parts.append(f"missing parameter(s) {missing}")
            if unknown:
                parts.append(f"unknown parameter(s) {unknown}")
            raise ValueError(f"{src}: '{j}' of controller '{spec.name}': " + "; ".join(parts)
                             + f" (expected: {', '.join(spec.param_names)})")
        by_name = {str(k): v for k, v in block.items()}
        for n in spec.param_names:
            vector.append(_number(by_name[n], f"{src}: '{j}.{n}'"))
    overrides = _bounds_overrides(data.get("bounds"), spec, src)
    header = data.get("header")
    vec = check_vector(spec, vector)
    return GainsFile(spec.name, vec, spec,
                     {"path": str(path), "header": header, "bounds": overrides or None})


def load_bounds(path, controller: "str | ControllerSpec | None" = None) -> dict:
    """Search-range overrides from a YAML file: either a top-level ``bounds:`` mapping (a gains file
    also qualifies) or the whole file as ``{name: [lower, upper]}``, names as in
    :meth:`ControllerSpec.bounds` (``kd`` for all joints, ``joint2.kd`` for one). A ``controller:``
    field in the file, or the ``controller`` argument (a name or a spec), validates the names; both
    given must agree. Returns ``{name: (lower, upper)}`` for :meth:`ControllerSpec.bounds`."""
    if isinstance(controller, ControllerSpec):
        controller = controller.name
    data, src = _read_yaml(path, "bounds file")
    file_ctrl = data.get("controller")
    if controller is not None and file_ctrl is not None and file_ctrl != controller:
        raise ValueError(f"{src}: field 'controller' is '{file_ctrl}' but bounds for '{controller}' "
                         f"were asked for")
    name = controller if controller is not None else file_ctrl
    spec = None
    if name is not None:
        try:
            spec = get_spec(name)
        except ValueError as exc:
            raise ValueError(f"{src}: field 'controller': {exc}") from None
    if "bounds" in data:
        extra = sorted(str(k) for k in set(data) - _TOP_KEYS)
        if extra:
            raise ValueError(f"{src}: unknown field(s) {extra}")
        raw = data["bounds"]
    else:
        raw = {k: v for k, v in data.items() if k not in ("controller", "header")}
    return _bounds_overrides(raw, spec, src)


def _plain(obj):
    """``obj`` with numpy scalars/arrays and tuples made plain YAML-safe Python (others as str)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)


def _fmt(x: float) -> str:
    """A float as YAML that PyYAML reads back as the same float (``1e-05`` would be a string)."""
    s = repr(float(x))
    if "e" in s and "." not in s.split("e")[0]:
        m, ex = s.split("e")
        s = f"{m}.0e{ex}"
    return s


def save_gains(path, controller: str, vector, header: dict | str | None = None,
               bounds: dict | None = None) -> Path:
    """Write a gains file that :func:`load_gains` reads back to the same vector (bit for bit).

    ``header`` (a mapping, e.g. ``{"seed": 3, "command": "..."}``, or a string) is written both as
    comment lines at the top and, for readers, as the ``header:`` field. ``bounds`` (optional)
    becomes the ``bounds:`` overrides."""
    spec = get_spec(controller)
    vec = check_vector(spec, vector)
    lines = [f"# Gains of controller '{spec.name}' ({spec.equations}): {spec.description}.",
             f"# {spec.n_params} parameters per joint, {spec.dim} in all."]
    if isinstance(header, dict):
        lines += [f"# {k}: {' '.join(str(v).splitlines())}" for k, v in header.items()]
    elif header:
        lines += [f"# {ln}" if ln.strip() else "#" for ln in str(header).splitlines()]
    lines.append(f"controller: {spec.name}")
    if header:
        dumped = yaml.safe_dump({"header": _plain(header)}, default_flow_style=False,
                                sort_keys=False, width=1000)
        lines += dumped.rstrip("\n").splitlines()
    n = spec.n_params
    for i, j in enumerate(JOINTS):
        lines.append(f"{j}:")
        for k, name in enumerate(spec.param_names):
            lines.append(f"  {name}: {_fmt(vec[i * n + k])}")
    if bounds:
        checked = _bounds_overrides(bounds, spec, "save_gains")
        lines.append("bounds:")
        for key, (lo, hi) in checked.items():
            lines.append(f"  {key}: [{_fmt(lo)}, {_fmt(hi)}]")
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("\n".join(lines) + "\n")
    return p
