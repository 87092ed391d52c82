"""Reading the project's YAML files with errors that name the file (one helper for all loaders)."""
from __future__ import annotations

from pathlib import Path


def parse_yaml(text: str, source: str):
    """``yaml.safe_load(text)``; malformed YAML raises ValueError("<source> is not valid YAML:
    ...").
    """
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"{source} is not valid YAML: {exc}") from None


def read_yaml(path, source: str, missing: str | None = None):
    """The parsed content of the YAML file ``path``. ``source`` names it in messages (e.g.
    "arm_params_file 'x.yaml'"); a missing file raises ValueError(``missing`` or "<source> does not
    exist").
    """
    p = Path(str(path))
    if not p.is_file():
        raise ValueError(missing or f"{source} does not exist")
    return parse_yaml(p.read_text(), source)
