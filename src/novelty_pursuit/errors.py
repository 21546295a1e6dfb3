"""The one exception type the command line turns into a one-line message."""


class NoveltyPursuitError(Exception):
    """Bad input from the user: an unknown name, a malformed file, a bad number.

    The CLI prints ``novelty-pursuit: error: <message>`` and exits non-zero; library
    users catch it like any other exception.
    """


class NoveltyPursuitInterrupted(Exception):
    """Ctrl-C, caught: the message says what was kept; the CLI prints it and exits 130."""
