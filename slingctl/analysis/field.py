"""The measured launch for the analyses, with a bad file reported as a one-line user error."""

from __future__ import annotations

from ..errors import SlingctlError
from ..fielddata import FieldTrajectory, default_field_data_path, load_field_data


def load_field(path=None) -> FieldTrajectory:
    """The field trajectory at `path` (default: the shared recording), or SlingctlError."""
    try:
        return load_field_data(path if path is not None else default_field_data_path())
    except (FileNotFoundError, ValueError) as exc:
        raise SlingctlError(" ".join(str(exc).split())) from None
