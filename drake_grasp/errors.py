"""The one exception type the command line turns into ``error: ...`` and exit status 2, and the reading of a
user's YAML file through it."""

from pathlib import Path
from typing import Any

import yaml


class UserError(Exception):
    """Bad input from the user: a file, field or value at fault. The message names it, in one line."""


def read_yaml(path: str | Path, what: str) -> Any:
    """The YAML document in the user's file ``path`` (``what`` it should be, for the message), or a one-line
    :class:`UserError` naming the file: unreadable, or malformed YAML."""
    try:
        return yaml.safe_load(Path(path).read_text())
    except OSError as e:
        raise UserError(f"{path}: cannot read {what} ({e.strerror})") from None
    except yaml.YAMLError as e:
        raise UserError(f"{path}: malformed YAML ({str(e).splitlines()[0]})") from None
