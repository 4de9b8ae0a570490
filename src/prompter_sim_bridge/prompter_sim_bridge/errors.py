"""The error every scene source raises, in a module of its own so that the sources (procedural,
ALFRED) and the id dispatch in :mod:`.episodes` need not import one another for it."""


class EpisodeError(ValueError):
    """An episode id that names no episode; the message says what was expected."""
