"""Configs as plain data (dicts, lists, str, numbers) for YAML run folders and checkpoints, and the output
folders they are written to."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from hacl.errors import HaclError


def plain(value: Any) -> Any:
    """A frozen-dataclass config (or anything inside one) as YAML/JSON-safe plain data.

    A curriculum's config (a class tagged with ``sampler_name``) keeps its sampler's name as the key
    ``name``, so that a union of them reads back as the right type.
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        data = {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        tag = getattr(type(value), "sampler_name", None)
        return {"name": tag, **data} if tag else data
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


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
