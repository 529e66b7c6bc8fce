"""Errors raised for bad user input. Each names the offending field and the reason."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input given by a user (file, CLI flag, request field).

    ``field`` is a dotted path to the offending value, ``reason`` says what is wrong.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")

    def __reduce__(self):
        """Picklable (an error raised in a worker process reaches the parent as it is)."""
        return (InputError, (self.field, self.reason))
