"""Every tyro internal hacl reaches past tyro's public API, in one place (tyro as pinned in constraints.txt;
``tests/adapters/test_tyro.py`` checks each against the installed release):

- ``tyro._errors.on_parse_error``, a context manager that hands each parse failure to a callback instead of
  printing tyro's box;
- the failure records it hands over and their attributes: ``UnrecognizedArgs`` (``tokens``, ``prog``),
  ``InvalidChoice`` (``argument``, ``value``, ``choices``), ``BadValue`` (``argument``, ``offending_value``),
  ``MissingArgs`` (``missing_arguments``, each with ``arg``), ``InstantiationFailure`` (``argument``,
  ``message``), and every ``argument``'s ``display_name()``.

Without the hook (another tyro), tyro's own message stands.
"""

from __future__ import annotations

import contextlib

from hacl.errors import HaclError

try:
    from tyro import _errors as parse_errors
except ImportError:  # pragma: no cover
    parse_errors = None

INTERNALS = {
    "on_parse_error": (),
    "UnrecognizedArgs": ("tokens", "prog"),
    "InvalidChoice": ("argument", "value", "choices"),
    "BadValue": ("argument", "offending_value"),
    "MissingArgs": ("missing_arguments",),
    "InstantiationFailure": ("argument", "message"),
}
"""The names of ``tyro._errors`` used here, and the attributes read from each."""


def describe(event: object) -> str:
    """One line for a tyro parse failure: the option, the value and what was wrong with it."""
    if isinstance(event, parse_errors.UnrecognizedArgs):
        given = " ".join(event.tokens)
        return f"unrecognized option{'s' if len(event.tokens) > 1 else ''} {given} (see {event.prog} --help)"
    if isinstance(event, parse_errors.InvalidChoice):
        choices = ", ".join(choice for choice in event.choices if choice != "None")  # None: the option's absence
        return f"{event.argument.display_name()}: '{event.value}' is not one of {choices}"
    if isinstance(event, parse_errors.BadValue):
        name = event.argument.display_name()
        return (
            f"{name} needs a value"
            if event.offending_value is None
            else f"{name} takes no value ('{event.offending_value}')"
        )
    if isinstance(event, parse_errors.MissingArgs):
        return "missing " + ", ".join(missing.arg.display_name() for missing in event.missing_arguments)
    if isinstance(event, parse_errors.InstantiationFailure):
        where = f"{event.argument.display_name()}: " if event.argument is not None else ""
        message = (event.message.strip().splitlines() or ["invalid value"])[0]
        return where + message.replace("{None}|", "")  # "no type matching {None}|FLOAT": the option may be absent
    return f"invalid arguments for {event.prog} (see {event.prog} --help)"


def _raise_one_line(event: object) -> None:
    raise HaclError(describe(event))


def one_line_parse_errors():
    """While parsing, a tyro failure raises a one-line HaclError instead of printing tyro's box."""
    hook = getattr(parse_errors, "on_parse_error", None)
    return hook(_raise_one_line) if hook is not None else contextlib.nullcontext()
