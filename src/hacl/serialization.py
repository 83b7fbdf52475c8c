"""Configs as plain data (dicts, lists, str, numbers) for YAML run folders and checkpoints and back, and the
output folders they are written to.

:func:`plain` and :func:`build_config` are each other's inverse: ``build_config(type(c), plain(c), ...) == c`` for
every config of the package. A config class tagged with a name (:func:`tag`: a curriculum's config, by its
sampler's name) writes that name as the key ``name``, so that a field typed as a union of tagged classes reads back
as the right one.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Literal

from hacl.errors import HaclError

SCALARS = {int: "an int", float: "a number", str: "a string", bool: "true or false"}
"""The scalar field types a value is checked against, as an error message names them."""
TAGGED: dict[str, type] = {}
"""The tagged config classes by their tag."""


def tag(config_class: type, name: str) -> None:
    """Make ``config_class`` write ``name`` into its plain form and read back from it."""
    config_class.sampler_name = name
    TAGGED[name] = config_class


def plain(value: Any) -> Any:
    """A frozen-dataclass config (or anything inside one) as YAML/JSON-safe plain data."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        data = {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        name = getattr(type(value), "sampler_name", None)
        return {"name": name, **data} if name else data
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def build_config(config_class: type, data: dict[str, Any], where: str) -> Any:
    """A frozen config dataclass from plain data, each value read as its field's type: nested configs from dicts,
    tuples from lists, paths from strings, a Literal only as one of its values, a tagged union by the ``name`` its
    dict carries. A wrong name, key, type or value is one :class:`HaclError` naming the field. An option the class
    lists in ``REMOVED_OPTIONS`` (an older version's) is read and ignored."""
    if not isinstance(data, dict):
        raise HaclError(f"{where} must be a mapping of options, got {data!r}")
    fields = [f.name for f in dataclasses.fields(config_class)]
    hints = typing.get_type_hints(config_class)
    removed = getattr(config_class, "REMOVED_OPTIONS", ())
    name = getattr(config_class, "sampler_name", None)
    if name is not None and data.get("name", name) != name:
        raise HaclError(f"{where} is the config of '{name}', not of {data['name']!r}")
    data = {k: v for k, v in data.items() if name is None or k != "name"}
    values = {}
    for key, value in data.items():
        if key in removed:
            continue
        if key not in fields:
            raise HaclError(f"{where} has no option '{key}' (options: {', '.join(fields)})")
        values[key] = _conform(value, hints[key], f"{where}.{key}")
    try:
        return config_class(**values)
    except TypeError as err:
        raise HaclError(f"{where}: {err}") from None


def _conform(value: Any, kind: Any, where: str) -> Any:
    """``value`` read as type ``kind``, or one HaclError saying what ``where`` must be."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is typing.Annotated:
        return _conform(value, args[0], where)
    if origin in (typing.Union, types.UnionType):
        return _conform_union(value, args, where)
    if origin is Literal:
        if any(value == choice and type(value) is type(choice) for choice in args):
            return value
        raise HaclError(f"{where} must be {_describe(kind)}, got {value!r}")
    if origin is tuple:
        return _conform_tuple(value, args, where)
    if dataclasses.is_dataclass(kind):
        if isinstance(value, kind):
            return value
        if isinstance(value, dict):
            return build_config(kind, value, where)
        raise HaclError(f"{where} must be a mapping of options, got {value!r}")
    if kind in SCALARS and not _is_a(value, kind):
        raise HaclError(f"{where} must be {_describe(kind)}, got {value!r}")
    if kind is Path and isinstance(value, str):
        return Path(value)
    return value


def _conform_union(value: Any, members: tuple[Any, ...], where: str) -> Any:
    if value is None and type(None) in members:
        return None
    classes = tuple(typing.get_args(m)[0] if typing.get_origin(m) is typing.Annotated else m for m in members)
    if all(hasattr(c, "sampler_name") for c in classes):  # a tagged union: the dict's name says which
        if isinstance(value, classes):
            return value
        name = value.get("name") if isinstance(value, dict) else None
        if name not in TAGGED:
            raise HaclError(f"{where}: unknown curriculum {name!r} (known: {', '.join(sorted(TAGGED))})")
        return build_config(TAGGED[name], value, where)
    kinds = [m for m in members if m is not type(None)]
    for kind in kinds:
        try:
            return _conform(value, kind, where)
        except HaclError:
            if len(kinds) == 1:
                raise
    raise HaclError(f"{where} must be {' or '.join(_describe(k) for k in kinds)}, got {value!r}")


def _describe(kind: Any) -> str:
    if typing.get_origin(kind) is Literal:
        choices = typing.get_args(kind)
        return repr(choices[0]) if len(choices) == 1 else f"one of {', '.join(map(repr, choices))}"
    return SCALARS.get(kind) or f"a {getattr(kind, '__name__', kind)}"


def _conform_tuple(value: Any, args: tuple[Any, ...], where: str) -> tuple:
    if not isinstance(value, list | tuple):
        raise HaclError(f"{where} must be a list, got {value!r}")
    if len(args) == 2 and args[1] is Ellipsis:
        args = (args[0],) * len(value)
    elif len(value) != len(args):
        raise HaclError(f"{where} needs {len(args)} values, got {len(value)}")
    return tuple(_conform(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))


def _is_a(value: Any, kind: type) -> bool:
    """An int counts as a float; a bool counts only as a bool."""
    if kind is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    return isinstance(value, kind) and (kind is bool or not isinstance(value, bool))


def portable(train_config: dict[str, Any]) -> dict[str, Any]:
    """A plain TrainConfig with ``log_dir`` as ``.`` (the folder that holds the run), for files that are committed
    or shipped: they name no path of the machine the run trained on."""
    return train_config | {"log_dir": "."}


def file_in_the_way(path: Path) -> Path | None:
    """The first of ``path`` and its parents that exists but is not a folder (None if there is none)."""
    path = Path(path)
    return next((p for p in (path, *path.parents) if p.exists() and not p.is_dir()), None)


def check_output_folder(path: Path) -> Path:
    """``path``, or one line if a file stands where it or one of its parents would be (checked before work
    whose output goes there)."""
    path = Path(path)
    blocker = file_in_the_way(path)
    if blocker is not None:
        raise HaclError(f"cannot write into {path}: {blocker} is a file")
    return path


def make_output_folder(path: Path) -> Path:
    """Create ``path`` as a folder (parents included), or one line saying why it cannot be one."""
    path = check_output_folder(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise HaclError(f"cannot create {path}: {err.strerror}") from None
    return path
