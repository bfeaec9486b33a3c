"""Progress bars on long work: shown on a terminal, quiet when stderr is not a TTY."""

from __future__ import annotations

import sys
from typing import Iterable, TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(items: Iterable[T], **kwargs) -> Iterable[T]:
    return tqdm(items, disable=not sys.stderr.isatty(), dynamic_ncols=True, **kwargs)
