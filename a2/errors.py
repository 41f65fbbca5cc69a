"""The one error type that the ``a2`` commands report as a message instead of a traceback."""


class UsageError(Exception):
    """A bad flag or a mismatching output folder: reported before any work, exit 2."""
