"""The study sections of the configuration: one file per study, ``config/<study>.yaml``.

``config.yaml`` is the default campaign alone; each study that is not part of it (the accuracy
study, the quasi-2D cells and their two dispersion studies, the paper-readings study) keeps its
section in ``config/<study>.yaml`` under the same top-level key, as the Snakemake workflow catalog
lays out its configs.  A campaign config that has its own ``<study>:`` lays it over the file's, key by
key (mappings merge, anything else is replaced); one that has none gets the file's.  Every reader of
a study section goes through :func:`section` or :func:`read_section`, so a section has one home.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path

#: The folder of the study files (beside config.yaml).
CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"
#: The studies with a section of their own, each in CONFIG_DIR / "<study>.yaml".
STUDIES = ("accuracy", "quasi2d", "quasi2d_dispersion", "quasi2d_dispersion2", "paper_readings",
           "layer3d")


def study_file(name: str) -> Path:
    """config/<name>.yaml."""
    return CONFIG_DIR / f"{name}.yaml"


def _merge(base: dict, extra: Mapping) -> dict:
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            _merge(base[k], v)
        else:
            base[k] = copy.deepcopy(v)
    return base


def default_section(name: str) -> dict:
    """The section ``name`` of config/<name>.yaml (a copy; {} when the file is absent).  A file that is
    not a mapping with that key is a SceneError naming the file."""
    from .errors import SceneError
    from .yamlio import read_yaml_mapping

    path = study_file(name)
    if not path.is_file():
        return {}
    sec = read_yaml_mapping(str(path), "a mapping of config keys").get(name)
    if not isinstance(sec, Mapping):
        raise SceneError(str(path), sec, f"a mapping under the key {name}:")
    return copy.deepcopy(dict(sec))


def section(name: str, data: Mapping | None = None) -> dict:
    """The study section ``name``: config/<name>.yaml's with ``data[name]`` (a config's own section,
    if it has one) laid over it."""
    own = (data or {}).get(name) if isinstance(data, Mapping) else None
    base = default_section(name)
    return _merge(base, own) if isinstance(own, Mapping) else base


def read_section(config: str | Path | None, name: str) -> dict:
    """The study section ``name`` for a command line's ``--config FILE``: FILE's own section laid over
    config/<name>.yaml's (FILE may be config.yaml, a campaign file or the study file itself)."""
    from .yamlio import read_yaml_mapping

    data = read_yaml_mapping(str(config), "a mapping of config keys") if config else {}
    return section(name, data)


def with_studies(data: dict, known=STUDIES) -> dict:
    """``data`` (a config mapping, changed in place) with every study section filled from config/
    (only the studies in ``known``: a schema's properties, when it has no such key it knows none)."""
    for name in (n for n in STUDIES if n in known):
        sec = section(name, data)
        if sec:
            data[name] = sec
    return data
