"""The one exception type for bad input, and the one-line form of any exception a user sees."""


class InputError(ValueError):
    """Input that mintet cannot accept (bad points, malformed files, bad options)."""


class NotConvexError(InputError):
    """Points not in convex position: one lies inside their hull, or on it without being a corner.

    Its own type so that callers can name the remedy (``mintet.hull_corners``, ``--hull``).
    """


def one_line(exc: BaseException) -> str:
    """``Type: first line of the message`` (the type alone for an empty message)."""
    text = str(exc).strip().splitlines()
    msg = text[0] if text else ""
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__
