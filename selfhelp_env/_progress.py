"""Progress bars for long loops: tqdm when asked for, the plain iterable otherwise."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from tqdm.auto import tqdm


def progress_bar(iterable: Iterable[Any], progress: bool, **kwargs: Any) -> Iterable[Any]:
    """``tqdm(iterable, **kwargs)`` when ``progress`` is true, else ``iterable`` itself."""
    return tqdm(iterable, **kwargs) if progress else iterable
