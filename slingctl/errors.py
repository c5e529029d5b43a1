"""The one exception type users see: a problem they can fix, said in one line."""


class SlingctlError(Exception):
    """Bad input (parameter name, value, unit, file) or a failed launch, with what to do."""
