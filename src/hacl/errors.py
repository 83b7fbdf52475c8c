"""The one exception type the CLI turns into a single line on stderr."""


class HaclError(Exception):
    """A problem with the user's input (a name, a config value, a file): shown as one line, exit code 2.

    Deliberately not a ValueError, so argument parsers pass it through instead of reformatting it.
    """


class TrainingInterrupted(HaclError):
    """Ctrl-C or SIGTERM during ``hacl train``: the iteration finished, a checkpoint and the report were written.

    The CLI shows it as one line and exits 130 (the shell's code for an interrupt); ``--resume`` continues.
    """

    exit_code = 130
