"""How big and how long a launch will be, said before it starts, and its progress while it runs.

The usual launch is small: 0.2 s of model time on the 0.1 ms grid is 2,001 samples, about 1 MB
of CSV and a fraction of a second. A horizon typed without its unit (``--stop-time 200`` for
200 ms) makes it a thousand times larger. Before a launch estimated at more than
:data:`NOTE_BYTES` of CSV or :data:`NOTE_SECONDS` of work, a command prints one line with the
estimate on stderr, and such a launch shows its progress there (:mod:`slingctl.progress`: the
Model Exchange launch's model time, the CSV's rows). The Co-Simulation launch itself runs in
one native call and takes about 1.5 µs per sample (at most some 15 s within the memory limit of
a launch).

The rates are those of the development machine (2 cores), rounded up: an estimate, not a
promise.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Bytes of CSV per cell (``repr`` of a float and a comma; 17.4 measured on a sim1 launch).
CSV_BYTES_PER_CELL = 18
#: Seconds per cell of writing CSV (5.7 µs measured).
CSV_SECONDS_PER_CELL = 6e-6
#: Seconds per sample of a launch: Co-Simulation (native loop; 1.4 µs measured) and Model
#: Exchange (CVode through FMPy; 0.24 ms measured on the 0.1 ms grid).
LAUNCH_SECONDS_PER_SAMPLE = {"cs": 1.5e-6, "me": 2.5e-4}
#: Beyond either of these a launch is announced and shows progress.
NOTE_BYTES = 100e6
NOTE_SECONDS = 10.0


@dataclass(frozen=True)
class LaunchSize:
    """The estimated size of one launch.

    Attributes
    ----------
    samples, columns : int
        Rows (time samples) and columns (time and the outputs) of its record.
    interface : str
        "cs" or "me".
    csv : bool
        Whether the record is written as CSV.
    """

    samples: int
    columns: int
    interface: str = "cs"
    csv: bool = False

    @property
    def csv_bytes(self) -> float:
        """Bytes of the CSV file (0 when no CSV is written)."""
        return self.samples * self.columns * CSV_BYTES_PER_CELL if self.csv else 0.0

    @property
    def launch_seconds(self) -> float:
        """Seconds of the launch itself."""
        return self.samples * LAUNCH_SECONDS_PER_SAMPLE[self.interface]

    @property
    def seconds(self) -> float:
        """Seconds of the launch and of writing its CSV."""
        writing = self.samples * self.columns * CSV_SECONDS_PER_CELL if self.csv else 0.0
        return self.launch_seconds + writing

    @property
    def large(self) -> bool:
        """Far beyond the usual: more than NOTE_BYTES of CSV or NOTE_SECONDS of work."""
        return self.csv_bytes > NOTE_BYTES or self.seconds > NOTE_SECONDS

    def note(self, stop_time: float, output_interval: float) -> str:
        """The line announcing this launch (see the module docstring)."""
        output = f"about {_bytes(self.csv_bytes)} of CSV and " if self.csv else "about "
        return (f"--stop-time {_time(stop_time)} at --output-interval {_time(output_interval)} is "
                f"{self.samples:,} samples x {self.columns} columns: {output}"
                f"{_duration(self.seconds)} of work (a time without a unit is in seconds; "
                "Ctrl-C stops)")


def _time(seconds: float) -> str:
    return f"{seconds:g} s" if seconds >= 1 else f"{seconds * 1e3:g} ms"


def _bytes(count: float) -> str:
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= size:
            return f"{count / size:.3g} {unit}"
    return f"{count:.0f} B"


def _duration(seconds: float) -> str:
    if seconds >= 3600:
        return f"{seconds / 3600:.2g} h"
    if seconds >= 60:
        return f"{seconds / 60:.2g} min"
    return f"{seconds:.2g} s"
