"""Progress bars on standard error (rich), so that standard output carries only results."""

from __future__ import annotations

from typing import Any


def stderr_progress(enabled: bool = True, transient: bool = False) -> Any:
    """A ``rich.progress.Progress`` that draws on stderr.

    It draws nothing when ``enabled`` is false or stderr is not a terminal, so a log or a
    captured stderr holds only warnings and errors.
    """
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        SpinnerColumn,
        TextColumn,
        TimeElapsedColumn,
    )

    console = Console(stderr=True)
    return Progress(
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=not enabled or not console.is_terminal,
        transient=transient,
    )


__all__ = ["stderr_progress"]
