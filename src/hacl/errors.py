"""The one exception type the CLI turns into a single line on stderr."""


class HaclError(Exception):
    """A problem with the user's input (a name, a config value, a file): shown as one line, exit code 2.

    Deliberately not a ValueError, so argument parsers pass it through instead of reformatting it.
    """
