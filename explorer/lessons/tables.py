"""Scene tables: the plain TOML tables a lesson writes its scenes in, merged step by step.

A lesson's ``[scene]`` table has exactly the fields of a scene file (:mod:`explorer.io.scenefile`);
each step's ``changes`` and each task's ``solution`` is a *partial* table merged onto the scene
before it (:func:`merge`):

- a table merges key by key (``{material = {ks = 0.0}}`` changes k_s only);
- a list replaces the old list (``lights = [{kind = "directional", direction = [1, 0, 0]}]``
  replaces every light);
- a table whose keys are light numbers, 0-based, merges into those lights:
  ``lights = {1 = {enabled = true}}`` switches the second light on; the next free number
  (``{2 = {kind = "point", position = [0, 3, 3]}}``) appends a light.

The merged table becomes a :class:`~explorer.core.scene.Scene` through the scene-file reader, so every
mistake is reported with the field's name, exactly as in a scene file.
"""

from __future__ import annotations

import copy
import json
import re
import tomllib
from typing import Any

from ..core.scene import Scene
from ..io.scenefile import scene_from_string, scene_to_string

Table = dict[str, Any]

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")      # fullmatch: "$" would let "ks\n" pass as bare


def merge(base: Table, changes: Table, where: str = "changes") -> Table:
    """A new table: ``changes`` merged onto ``base`` (see the module docstring); inputs unchanged.

    >>> merge({"material": {"ka": 0.1, "ks": 0.3}}, {"material": {"ks": 0.0}})
    {'material': {'ka': 0.1, 'ks': 0.0}}
    >>> merge({"lights": [{"kind": "point"}]}, {"lights": {"0": {"enabled": False}}})
    {'lights': [{'kind': 'point', 'enabled': False}]}
    """
    out = copy.deepcopy(base)
    for key, value in changes.items():
        old = out.get(key)
        if isinstance(value, dict) and isinstance(old, list):
            out[key] = _merge_indexed(old, value, f"{where}.{key}")
        elif isinstance(value, dict) and isinstance(old, dict):
            out[key] = merge(old, value, f"{where}.{key}")
        elif isinstance(value, dict) and key == "lights":
            out[key] = _merge_indexed([], value, f"{where}.{key}")
        else:
            out[key] = copy.deepcopy(value)
    return out


def _merge_indexed(old: list[Any], changes: Table, where: str) -> list[Any]:
    items = copy.deepcopy(old)
    for key in sorted(changes, key=lambda k: int(k) if str(k).isdigit() else -1):
        if not str(key).isdigit():
            raise ValueError(f"{where}: keys of a table that changes a list are item numbers "
                             f"(0 = the first), got {key!r}")
        index = int(key)
        value = changes[key]
        if not isinstance(value, dict):
            raise ValueError(f"{where}.{key}: must be a table of fields, got {value!r}")
        if index < len(items):
            items[index] = merge(items[index], value, f"{where}.{key}") \
                if isinstance(items[index], dict) else copy.deepcopy(value)
        elif index == len(items):
            items.append(copy.deepcopy(value))
        else:
            raise ValueError(f"{where}.{key}: there are only {len(items)} items (numbered from 0); "
                             f"the next one to add is {len(items)}")
    return items


def to_toml(table: Table) -> str:
    """A table as TOML text: one ``key = inline value`` line per top-level key.

    >>> print(to_toml({"viewer": "infinite", "material": {"ks": 0.0}}), end="")
    viewer = "infinite"
    material = {ks = 0.0}
    """
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in table.items())


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)   # a JSON string is a TOML basic string
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise ValueError(f"cannot write {value!r} ({type(value).__name__}) in a scene table")


def scene_from_table(table: Table, source: str) -> Scene:
    """The Scene a table describes; a mistake raises SceneFileError naming ``source`` and the field."""
    return scene_from_string(to_toml(table), source=source)


def table_from_scene(scene: Scene) -> Table:
    """The full scene table of a Scene (every field), e.g. to merge a change onto the UI's scene."""
    return tomllib.loads(scene_to_string(scene))


def apply_changes(scene: Scene, changes: Table, source: str = "<changes>") -> Scene:
    """``scene`` with a partial table merged onto it — e.g. a task's solution ("show me").

    >>> import explorer as ex
    >>> apply_changes(ex.Scene(), {"material": {"ks": 0.0}}).material.ks
    0.0
    """
    return scene_from_table(merge(table_from_scene(scene), changes), source)
