"""Curricula from other packages: the ``hacl.curricula`` entry-point group.

A package declares its sampler in its own ``pyproject.toml``::

    [project.entry-points."hacl.curricula"]
    my_sampler = "my_package.sampler:MySampler"

where ``MySampler`` is a :class:`hacl.curricula.Curriculum` subclass with a ``name`` and a frozen ``config_class``
(or the entry point names a module that registers its samplers with ``@register`` itself). Installed beside hacl,
it is a curriculum like the built-in ones: ``make_curriculum("my_sampler")``, ``hacl train --curriculum
my_sampler --curriculum.OPTION VALUE``, the test bed and the mjlab tasks. A plugin that fails to load, or that
reuses a name already taken, is left out with one line on stderr; hacl itself goes on.
"""

from __future__ import annotations

import importlib.metadata
import sys

from hacl.curricula.base import CURRICULA, Curriculum, register

GROUP = "hacl.curricula"


def load_plugins() -> list[str]:
    """Register every sampler the installed packages declare under :data:`GROUP`; the names registered."""
    added = []
    for entry in importlib.metadata.entry_points(group=GROUP):
        before = set(CURRICULA)
        try:
            loaded = entry.load()
        except Exception as err:  # a broken plugin must not break hacl: say which, and go on
            print(f"hacl: note: curriculum plugin '{entry.name}' ({entry.value}) did not load: {err}", file=sys.stderr)
            continue
        if isinstance(loaded, type) and issubclass(loaded, Curriculum):
            if CURRICULA.get(loaded.name) not in (None, loaded):
                print(
                    f"hacl: note: curriculum plugin '{entry.name}': the name '{loaded.name}' is taken", file=sys.stderr
                )
                continue
            register(loaded)
        added += sorted(set(CURRICULA) - before)
    return added
