"""The one exception type for bad input: its message is the single line a user sees."""


class InputError(ValueError):
    """Input that mintet cannot accept (bad points, malformed files, bad options)."""
