"""A campaign's output directory and its results table.

    DIR/.baxter-nash-output     the marker (this tool wrote DIR; --overwrite may replace it)
    DIR/campaign.yaml           the campaign, base inline (what --resume checks against)
    DIR/results.parquet         one row per finished run, rewritten as runs finish
    DIR/sessions.json           each invocation that ran runs: how many, workers, wall time
    DIR/.parts/rows.jsonl       the runs finished since the last rewrite, a line each

Each finished run is appended at once to the part file as one JSON line, flushed (a
line torn by a kill is skipped on reading), and the parts are merged into
results.parquet every few seconds and at the end, so a kill loses only the runs in
flight; a table read back keeps each index once. (A Parquet file per run cost 10 ms of
the main process a run, a twentieth of a core beside two workers; a line costs 0.1 ms.)
"""

import json
import os
import shutil
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from baxter_nash.diagrams.run.output_dir import (OutputError, check_creatable, claim, is_ours,
                                                 remove_created, remove_owned, resolve_out,
                                                 user_files, write_marker)

RESULTS = "results.parquet"
SESSIONS = "sessions.json"
CAMPAIGN = "campaign.yaml"
PARTS = ".parts"
ROWS = "rows.jsonl"
LEADING = ("index", "controller", "point", "sample", "status", "error", "wall_time_s")
TIMING = ("wall_time_s", "real_time_factor")      # the only columns that differ between runs
MERGE_EVERY_S = 5.0
SUMMARY = "summary.md"
FIGURES = ("outcomes.png", "distributions.png", "robustness_map.png")
OWNED = (CAMPAIGN, RESULTS, SESSIONS, SUMMARY, PARTS + "/", ".*.tmp",
         *(f"figures/{name}" for name in FIGURES))   # what the marker lists as this tool's


def flatten(metrics, prefix=""):
    """metrics.json as one flat row: nested keys joined by dots, list items numbered from
    1 (players), e.g. tracking_error_rms_rad.S0, cost_final.2."""
    row = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            row.update(flatten(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            row.update(flatten({str(k + 1): v for k, v in enumerate(value)}, f"{name}."))
        else:
            row[name] = value
    return row


def _table(rows):
    names = list(LEADING) + sorted({k for r in rows for k in r} - set(LEADING))
    return pa.table({n: pa.array([r.get(n) for r in rows]) for n in names})


def _write_atomic(table, path):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


class ResultStore:
    """The results of one campaign directory (see the module docstring): read from disk
    once, then kept in memory as runs are added, so a merge only writes."""

    def __init__(self, directory, create=True):
        self.dir = Path(directory)
        self.parts = self.dir / PARTS
        if create:
            self.parts.mkdir(exist_ok=True)
        self._by_index = self._read()
        self._merged_at = time.monotonic()
        self._lines = None

    def _read(self):
        rows = {}
        if (self.dir / RESULTS).exists():
            rows.update({r["index"]: r for r in pq.read_table(self.dir / RESULTS).to_pylist()})
        if (self.parts / ROWS).exists():
            for line in (self.parts / ROWS).read_text().splitlines():
                try:
                    r = json.loads(line)
                except ValueError:          # the line a kill tore
                    continue
                rows[r["index"]] = r
        return rows

    def rows(self):
        """Every finished run's row, one per index, by index, each with every column."""
        names = set(LEADING).union(*self._by_index.values())   # the columns a table has
        return [{n: self._by_index[i].get(n) for n in names} for i in sorted(self._by_index)]

    def done(self):
        return set(self._by_index)

    def add(self, row):
        if self._lines is None:
            self._lines = open(self.parts / ROWS, "a")
        self._lines.write(json.dumps(row) + "\n")
        self._lines.flush()
        self._by_index[row["index"]] = row
        if time.monotonic() - self._merged_at > MERGE_EVERY_S:
            self.merge()

    def merge(self):
        """Fold the part file into results.parquet (then empty it)."""
        rows = self.rows()
        if rows:
            _write_atomic(_table(rows), self.dir / RESULTS)
        if self._lines is not None:
            self._lines.close()
            self._lines = None
        (self.parts / ROWS).unlink(missing_ok=True)
        self._merged_at = time.monotonic()
        return rows

    def close(self):
        rows = self.merge()
        shutil.rmtree(self.parts, ignore_errors=True)
        return rows


def read_results(directory):
    """The finished table of a campaign directory as a list of rows (by index)."""
    path = Path(directory)
    if not (path / RESULTS).exists() and not (path / PARTS).exists():
        raise OutputError(f"{path}: no {RESULTS}; run the campaign first")
    return ResultStore(path, create=False).rows()


class CampaignDirectory:
    """The output directory of a campaign, locked while it runs.

    A new directory is made (with its missing parents); an existing one is continued with
    `resume` (it must hold the same campaign) or replaced with `overwrite` (only if this
    tool wrote it); anything else is refused before any run starts.
    """

    def __init__(self, out, campaign_text, resume=False, overwrite=False):
        self.target = resolve_out(out, "--out")
        self.text = campaign_text
        self.resume, self.overwrite = resume, overwrite
        self.created = []
        self.lock = None
        self.kept = []
        self._check()

    def _check(self):
        t = self.target
        if self.resume and self.overwrite:
            raise OutputError("--resume and --overwrite: choose one")
        if t.exists() and not t.is_dir():
            raise OutputError(f"--out: {t} exists and is not a directory; choose another path")
        if not t.exists() or not any(t.iterdir()):
            return check_creatable(t, "--out")
        if not is_ours(t):
            raise OutputError(f"--out: {t} is not empty and was not written by baxter-nash; "
                              "choose another directory")
        if self.resume:
            stored = (t / CAMPAIGN).read_text() if (t / CAMPAIGN).exists() else None
            if stored != self.text:
                raise OutputError(f"--resume: {t} holds a different campaign (its "
                                  f"{CAMPAIGN} differs); resume with the same file, or "
                                  "--overwrite to start again")
        elif not self.overwrite:
            raise OutputError(f"--out: {t} holds an earlier output; pass --resume to continue "
                              "it or --overwrite to replace it")
        else:
            user_files(t, "--out")          # refuses an earlier version's output now

    def __enter__(self):
        self.created, self.lock = claim(self.target, "--out")
        t = self.target
        if t.exists() and self.overwrite and is_ours(t):
            self.kept = remove_owned(t, "--out")
        if not t.exists():
            t.mkdir()
            self.created.append(t)
        write_marker(t, OWNED, kind="campaign")
        (t / CAMPAIGN).write_text(self.text)
        return self

    def _remove_created(self):
        if self.created and self.created[-1] == self.target:
            shutil.rmtree(self.target, ignore_errors=True)
        remove_created(self.created)
        self.created = []

    def keep(self):
        """Runs were written: keep the directory whatever happens next."""
        self.created = []

    def __exit__(self, exc_type, exc, tb):
        if self.lock is not None:
            self.lock.release()
        if self.created:              # nothing was run into it: leave no trace
            self._remove_created()
        return False


def record_session(directory, ran, wall_time_s, workers):
    """Append an invocation that ran runs to DIR/sessions.json; returns every session."""
    path = Path(directory) / SESSIONS
    sessions = read_sessions(directory)
    if ran:
        sessions.append(dict(runs=ran, workers=workers, wall_time_s=wall_time_s))
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(json.dumps(sessions, indent=1) + "\n")
        os.replace(tmp, path)
    return sessions


def read_sessions(directory):
    try:
        return json.loads((Path(directory) / SESSIONS).read_text())
    except (OSError, ValueError):
        return []
