"""The turn display and the paper's scanning station: how the loop talks to the person.

Sec. VI-C: "The start of a turn was signaled on the scanning display"; Sec. VII: "a camera
station where participants scanned blocks and were informed of their destinations after a
short delay. We use this delay to account for the human's higher relative speed to synchronize
human-robot actions." The live engine signals each turn (:meth:`TurnDisplay.signal_turn`) and
reads the blocks scanned since (:meth:`TurnDisplay.scans`). A scan tells the engine which block
the person took: the robot gives up an action on that same block (the turn rule's robot yields
on contention). The destination shown after the delay is the station's business.

Implementations: the simulated table (:class:`~sharedtable.live.sim_table.SimTable`, whose
simulated person scans its block at the turn signal and then waits ``scan_delay_s``) and
:class:`TerminalDisplay` (a lab without a station: the turn signal is printed; no scans). A
station's hardware (a barcode scanner and a screen) plugs in through the protocol; no driver
for one is included.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Protocol, TextIO, runtime_checkable


@dataclass(frozen=True)
class Scan:
    """A block scanned at the station: its id, at clock time ``t_s`` [s]."""

    block: str
    t_s: float


@runtime_checkable
class TurnDisplay(Protocol):
    """The person's side of the turn synchronisation."""

    def signal_turn(self, turn: int) -> None:
        """Show the start of turn ``turn`` (from 1): both agents start now."""
        ...

    def scans(self) -> list[Scan]:
        """The blocks scanned since the last call (empty without a station)."""
        ...


class TerminalDisplay:
    """The turn signal as a line on a terminal (stderr); no scanning station."""

    def __init__(self, out: TextIO | None = None) -> None:
        self.out = out

    def signal_turn(self, turn: int) -> None:
        out = self.out or sys.stderr
        out.write(f"turn {turn}: go\n")
        out.flush()

    def scans(self) -> list[Scan]:
        return []
