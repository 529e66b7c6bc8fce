"""The package's single exception type."""

from __future__ import annotations

__all__ = ["MessageError"]


class MessageError(ValueError):
    """A message failed validation or could not be parsed.

    ``field`` is the path of the offending value inside the message, for example
    ``"states.x[3]"`` or ``"commands.delta_port"`` (``"$"`` means the whole document);
    ``reason`` says what is wrong with it. ``str(err)`` is ``"<field>: <reason>"``.
    """

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(field, reason)
        self.field = field
        self.reason = reason

    def __str__(self) -> str:
        return f"{self.field}: {self.reason}"
