"""An FMU's log messages, kept for the error that quotes them, never printed.

fmpy's default logger prints every FMU message on stdout, which would break ``--json`` output
(stdout must be pure JSON) and show FMI internals; every FMU slingctl instantiates logs here.
"""

from __future__ import annotations

from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

#: How many of the latest messages are kept.
KEPT = 20
#: The FMU's log categories of its warnings, discarded steps and errors.
STATUS_CATEGORIES = ("logStatusWarning", "logStatusDiscard", "logStatusError")


class FmuLog:
    """Collects an FMU's log messages so errors can quote them."""

    def __init__(self) -> None:
        self.messages: list[str] = []

    def add(self, message: bytes | str | None) -> None:
        """Keep one message (bytes are decoded as UTF-8)."""
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        self.messages = (self.messages + [text])[-KEPT:]

    def last(self) -> str:
        """The latest message, or a sentence saying there is none."""
        return self.messages[-1] if self.messages else "no message from the FMU"

    def fmi2_callbacks(self) -> fmi2CallbackFunctions:
        """FMI 2 callbacks logging here (keep them alive as long as the instance)."""
        def log(env, name, status, category, message):
            self.add(message)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        return callbacks

    def fmi3_logger(self):
        """An FMI 3 log-message callback logging here."""
        def log(env, status, category, message):
            self.add(message)
        return log
