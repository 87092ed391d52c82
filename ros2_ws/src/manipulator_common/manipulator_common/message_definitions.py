"""ROS 2 message definitions from the ament index, type hashes and type names.

The definition text (``ros2msg``) is exactly what rosbag2's ``LocalMessageDefinitionSource`` builds
(the ``.msg`` files from the ``AMENT_PREFIX_PATH`` prefixes and the venv's own), except that each
field line is parsed against the complete :data:`PRIMITIVE_TYPES`, so ``wstring`` fields work. Used
by MCAP recording (``manipulator_recording.msgdefs`` re-exports it for the schemas) and the
Foxglove bridge (the channels' schemas). Errors are :class:`DefinitionError` (a ``ValueError``).
The format in detail: ``docs/recording.md``, "File format" ("Definition text").
"""
from __future__ import annotations

import importlib
import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path
from typing import Optional

__all__ = ["DefinitionError", "PRIMITIVE_TYPES", "normalize_type_name", "split_type",
           "msg_dependencies", "message_definition", "type_hash", "import_message_class",
           "clear_caches"]


class DefinitionError(ValueError):
    """A type whose definition cannot be found, read or resolved."""


def _os_error_text(exc: OSError) -> str:
    return f"{exc.strerror or exc}" + (f" (errno {exc.errno})" if exc.errno else "")


#: Every primitive type of a ROS 2 ``.msg`` field (rosidl_adapter's PRIMITIVE_TYPES).
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring"})

_NAME_RE = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE2_RE = re.compile(rf"^({_NAME_RE})/({_NAME_RE})$")
_TYPE3_RE = re.compile(rf"^({_NAME_RE})/({_NAME_RE})/({_NAME_RE})$")
_TYPE_TOKEN_RE = re.compile(r"^[a-zA-Z][a-zA-Z0-9_/]*$")
_MAX_DEPTH = 50


# =================================================================================================
# type names
# =================================================================================================
def normalize_type_name(type_name) -> str:
    """``pkg/msg/Type`` from ``pkg/msg/Type``, ``pkg/Type``, ``pkg.msg.Type`` or a message
    class/instance.
    """
    if not isinstance(type_name, str):
        cls = type_name if isinstance(type_name, type) else type(type_name)
        parts = getattr(cls, "__module__", "").split(".")
        if len(parts) >= 2 and parts[1] in ("msg", "srv", "action"):
            return f"{parts[0]}/{parts[1]}/{cls.__name__}"
        raise DefinitionError(f"cannot tell the ROS type of {cls!r}")
    name = type_name.strip().replace(".", "/")
    if _TYPE3_RE.match(name):
        return name
    if m := _TYPE2_RE.match(name):
        return f"{m.group(1)}/msg/{m.group(2)}"
    raise DefinitionError(f"invalid ROS message type name '{type_name}' (expected pkg/msg/Type)")


def split_type(name: str) -> tuple:
    """``(pkg, namespace, Type)`` of ``pkg/Type`` (namespace ``msg``) or ``pkg/ns/Type``."""
    if m := _TYPE2_RE.match(name):
        return m.group(1), "msg", m.group(2)
    if m := _TYPE3_RE.match(name):
        return m.group(1), m.group(2), m.group(3)
    raise DefinitionError(f"invalid ROS message type name '{name}'")


def import_message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` (``importlib.import_module('pkg.msg')``)."""
    pkg, ns, name = split_type(normalize_type_name(type_name))
    try:
        return getattr(importlib.import_module(f"{pkg}.{ns}"), name)
    except (ImportError, AttributeError) as exc:
        raise DefinitionError(f"message type '{type_name}' is not importable ({exc})") from None


# =================================================================================================
# the ament index
# =================================================================================================
def _ament_prefixes() -> list:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:  # the ROS wheels install an ament prefix into the venv itself
        prefixes.append(sys.prefix)
    return prefixes


@lru_cache(maxsize=None)
def _share_dirs(pkg: str, prefixes: tuple) -> tuple:
    """share/<pkg> directories: first those whose prefix registers pkg in the ament index."""
    indexed, other = [], []
    for prefix in prefixes:
        share = Path(prefix, "share", pkg)
        if Path(prefix, "share", "ament_index", "resource_index", "packages", pkg).exists():
            indexed.append(share)
        elif share.is_dir():
            other.append(share)
    return tuple(indexed + other)


def _interface_file(pkg: str, ns: str, name: str, ext: str) -> Optional[Path]:
    for share in _share_dirs(pkg, tuple(_ament_prefixes())):
        f = share / ns / f"{name}{ext}"
        if f.is_file():
            return f
    return None


def clear_caches() -> None:
    """Forget the cached definitions, hashes and share directories (after AMENT_PREFIX_PATH
    changed).
    """
    _share_dirs.cache_clear()
    _definition.cache_clear()
    _type_hash.cache_clear()


# =================================================================================================
# definitions
# =================================================================================================
def _field_base_type(token: str) -> str:
    """``pkg/Type`` of ``pkg/Type[<=3]``, ``string`` of ``string<=10[4]``."""
    base = token.split("[", 1)[0]
    return base.split("<=", 1)[0]


def msg_dependencies(text: str, pkg: str) -> list:
    """The non-primitive field types of a ``.msg`` text, sorted (std::set order), each once; a type
    without a package (``Inner``) is in ``pkg``.
    """
    deps = set()
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        base = _field_base_type(line.split(None, 1)[0])
        if not _TYPE_TOKEN_RE.match(base) or base in PRIMITIVE_TYPES:
            continue  # not a field line (e.g. a service's ---), or a primitive
        deps.add(base if "/" in base else f"{pkg}/{base}")
    return sorted(deps)


def _read_text(f: Path, ident: str) -> str:
    try:
        return f.read_bytes().decode("utf-8")
    except OSError as exc:
        raise DefinitionError(f"cannot read the definition of '{ident}' "
                              f"({f}): {_os_error_text(exc)}") from None
    except UnicodeDecodeError as exc:
        raise DefinitionError(f"the definition of '{ident}' ({f}) is not UTF-8 ({exc})") from None


@lru_cache(maxsize=None)
def _definition(root: str, prefixes: tuple) -> str:
    seen: set = set()

    def text_of(ident: str, needed_by: str, depth: int) -> str:
        if depth <= 0:
            raise DefinitionError("maximum recursion depth reached "
                                  f"resolving the definition of {root}")
        pkg, ns, name = split_type(ident)
        f = _interface_file(pkg, ns, name, ".msg")
        if f is None:
            why = f" (a field type of {needed_by})" if needed_by else ""
            raise DefinitionError(f"no .msg definition for '{ident}'{why} in the ament index "
                              f"(AMENT_PREFIX_PATH prefixes' share/{pkg}/{ns}/{name}.msg)")
        text = _read_text(f, ident)
        result = text
        for dep in msg_dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + "=" * 80 + "\n" + f"MSG: {dep}\n" + text_of(dep, ident, depth - 1)
        return result

    return text_of(root, "", _MAX_DEPTH)


def message_definition(type_name) -> str:
    """The full ``ros2msg`` definition text of ``type_name``, as rosbag2 writes it (see the module
    docstring). Raises :class:`DefinitionError` naming the type whose ``.msg`` is missing.
    """
    return _definition(normalize_type_name(type_name), tuple(_ament_prefixes()))


@lru_cache(maxsize=None)
def _type_hash(name: str, prefixes: tuple) -> str:
    pkg, ns, tname = split_type(name)
    f = _interface_file(pkg, ns, tname, ".json")
    if f is None:
        return ""
    try:
        for entry in json.loads(f.read_text()).get("type_hashes", []):
            if entry.get("type_name") == name:
                return str(entry.get("hash_string", ""))
    except (OSError, ValueError, AttributeError):
        pass
    return ""


def type_hash(type_name) -> str:
    """The ``RIHS01_...`` type description hash of ``type_name`` from rosidl's installed ``.json``,
    or ''.
    """
    return _type_hash(normalize_type_name(type_name), tuple(_ament_prefixes()))
