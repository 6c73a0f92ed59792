"""``optocell reproduce``: every computable number of the supplement beside optocell's (issue 23).

Runs the sections of the supplement (``--section``, default all: 4, 8, T2, T3, T4, 9, 10, 11, S1)
from the model alone and puts each printed value beside optocell's, with its relative
difference and a status: match (within the row's stated tolerance), rounding (within the printed
precision), deviation (documented), computed (the paper prints no number; checked against a
stated reference or bound) or failed.

With ``--out DIR``: DIR/report.md (one table per section, figure links), DIR/report.json (the
rows with the keys section, quantity, paper, optocell, rel_diff, status, note, ...; the counts
per status; the record: command line, versions, git commit, inputs, timings) and the figures
(PNG; not with --no-plots). ``--json`` prints the rows. Progress per section on stderr (off
with --quiet or when stderr is not a terminal).

Exit status: 0 when every row is match, rounding, a documented deviation or computed within
its check; 1 when any row falls outside its documented tolerance (so CI can run it).
"""

from __future__ import annotations

import sys
import time

from . import options
from .common import print_json

__all__ = ["register", "run"]


def register(sub):
    options.add_command(sub, "reproduce", run,
                        "the supplement's numbers beside optocell's: report.md, report.json, figures (issue 23)",
                        doc=__doc__)


class _SectionBar:
    """tqdm over the sections on stderr (only on a terminal, not with --quiet)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr.isatty()
        self.bar = None

    def __call__(self, done: int, total: int, key) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="section", desc="reproduce", leave=False, file=sys.stderr)
        self.bar.n = done
        self.bar.set_postfix_str(f"section {key}" if key else "done")
        self.bar.refresh()
        if key is None:
            self.bar.close()


def _argv(args) -> list:
    """The command line as given options (in-process calls have no sys.argv of their own)."""
    out = ["optocell", "reproduce"]
    if args.out is not None:
        out += ["--out", str(args.out)]
    for s in args.section or ():
        out += ["--section", s]
    out += [f for f, on in (("--json", args.json), ("--no-plots", args.no_plot), ("--quiet", args.no_progress),
                            ("--overwrite", args.overwrite)) if on]
    return out


def run(args) -> int:
    from .. import reproduce
    from ..reproduce.record import run_record

    args = options.checked(args)  # --section, --out, --json, --no-plots, --quiet, --overwrite: their rows
    keys = reproduce.section_keys(args.section)
    t0 = time.perf_counter()
    sections = reproduce.run(keys, progress=_SectionBar(not args.no_progress))
    record = run_record(_argv(args), sections, time.perf_counter() - t0)
    if args.out is not None:
        from ..io.outdir import staged_dir
        from ..reproduce.report import write_report

        with staged_dir(args.out, "reproduce", overwrite=bool(args.overwrite)) as tmp:
            write_report(tmp, sections, record, figures=not args.no_plot)
    failed = reproduce.failed_rows(sections)
    if args.json:
        from ..reproduce.report import row_dicts

        print_json(row_dicts(sections))
    else:
        _print_summary(sections, failed, args.out, record["wall_s"], bool(args.no_plot))
    return 1 if failed else 0


def _print_summary(sections, failed, out, wall_s: float, no_plot: bool) -> None:
    from ..reproduce import status_counts

    rows = [r for s in sections for r in s.rows]
    counts = status_counts(rows)
    print(f"{len(rows)} rows in {len(sections)} sections ({wall_s:.1f} s): "
          + ", ".join(f"{n} {s}" for s, n in counts.items()))
    for s in sections:
        c = status_counts(s.rows)
        print(f"  {s.key:>3}  {s.title}: " + ", ".join(f"{n} {k}" for k, n in c.items() if n))
    for r in failed:
        print(f"  FAILED [{r.section}] {r.quantity}: optocell {r.optocell:.6g}, paper {r.paper_text}; {r.tolerance}")
    if out is not None:
        print(f"wrote {out}/report.md, report.json" + ("" if no_plot else " and the figures"))
