"""The package's error type."""


class ControllerError(ValueError):
    """A controller gain or setting is invalid; the message names it and its range."""
