"""Helpers shared by the subcommand modules (argument types, JSON printing, output folders)."""

from __future__ import annotations

import argparse
import sys



def number_type(name: str, lo: float = float("-inf"), lo_open: bool = False):
    """argparse type: a finite float ≥ ``lo`` (> ``lo`` if ``lo_open``), else a one-line error
    naming the option (:func:`optocell.errors.require_range`)."""
    from ..errors import InputError, require_range

    def parse(text: str) -> float:
        try:
            return require_range(text, name, lo, lo_open=lo_open)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def positive_float(name: str):
    """argparse type: a finite float > 0."""
    return number_type(name, 0.0, lo_open=True)


def finite_float(name: str):
    """argparse type: a finite float."""
    return number_type(name)


def print_json(obj) -> None:
    from ..io.atomic import dumps_json

    text = dumps_json(obj)  # strict JSON: a NaN/inf anywhere is refused, naming its key
    sys.stdout.write(text + "\n")


def print_table(rows: dict) -> None:
    """Print ``{label: value}`` as an aligned two-column table."""
    width = max((len(k) for k in rows), default=0)
    for k, v in rows.items():
        if isinstance(v, float):
            v = f"{v:.6g}"
        print(f"{k:<{width}}  {v}")


class Progress:
    """A tqdm bar created on the first update (stderr; disabled with --no-progress or --json)."""

    def __init__(self, unit: str, enabled: bool = True):
        self.unit = unit
        self.enabled = enabled
        self.bar = None
        self.last = 0

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit=self.unit, desc=f"{self.unit}s", leave=False)
        self.bar.update(done - self.last)
        self.last = done

    def close(self):
        if self.bar is not None:
            self.bar.close()


class ElapsedBar:
    """A tqdm bar of elapsed against estimated seconds, ticked by a thread, for a task that reports
    no progress of its own (gmsh meshing); see :func:`optocell.resources.long_task`."""

    def __init__(self, what: str, estimate_s: float):
        self.what, self.estimate = what, estimate_s

    def __enter__(self):
        import threading
        import time

        from tqdm import tqdm

        self.bar = tqdm(total=round(self.estimate, 1), unit="s", desc=f"{self.what} (estimate)", leave=False,
                        bar_format="{desc}: {n:.0f}/{total:.0f} s |{bar}|")
        self.stop = threading.Event()
        t0 = time.monotonic()

        def tick():
            while not self.stop.wait(0.5):
                self.bar.n = min(time.monotonic() - t0, self.bar.total)
                self.bar.refresh()

        self.thread = threading.Thread(target=tick, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()
        self.bar.close()
        return False
