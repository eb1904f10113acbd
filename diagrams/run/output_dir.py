"""Output locations that never destroy a user's files and never leave half a result.

A run writes into a hidden sibling directory, marks it as this tool's output, and moves
it into place only at the end. `--overwrite` replaces only a directory (or file) that
carries this tool's marker; anything else is refused. A lock next to the output makes a
second run into the same place fail at once instead of racing. Everything created on
the way (parent directories, the staging directory, the lock) is removed if the run
fails or is interrupted.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

MARKER = ".baxter-nash-output"
MARKER_SCHEMA = "baxter-nash/output/1"


class OutputError(Exception):
    """An output location cannot be used; the message names it and the fix."""


def resolve_out(out, option):
    if out is None or str(out).strip() == "":
        raise OutputError(f"{option}: empty path; name a directory to write into")
    return Path(out).expanduser().resolve()


def is_ours(path):
    """Whether `path` is a directory this tool wrote (it carries the marker)."""
    marker = Path(path) / MARKER
    try:
        return json.loads(marker.read_text()).get("schema") == MARKER_SCHEMA
    except (OSError, ValueError, AttributeError):
        return False


def missing_parents(path):
    """The ancestors of `path` that do not exist yet, outermost first."""
    missing = []
    for parent in path.parents:
        if parent.exists():
            break
        missing.append(parent)
    return missing[::-1]


class Lock:
    """An exclusive lock on an output path: a directory `.<name>.lock` beside it, made
    atomically; a lock left by a process that no longer runs is taken over."""

    def __init__(self, target):
        self.target = target
        self.path = target.parent / f".{target.name}.lock"
        self.held = False

    def acquire(self):
        for _ in range(2):
            try:
                self.path.mkdir()
                (self.path / "pid").write_text(str(os.getpid()))
                self.held = True
                return self
            except FileExistsError:
                if not self._stale():
                    raise OutputError(f"{self.target}: another "
                                      f"baxter-nash process is writing it (lock {self.path}); "
                                      "wait for it or choose another output") from None
                shutil.rmtree(self.path, ignore_errors=True)
        raise OutputError(f"{self.path}: could not take the lock")

    def _stale(self):
        try:
            pid = int((self.path / "pid").read_text())
        except (OSError, ValueError):
            return False
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        return False

    def release(self):
        if self.held:
            shutil.rmtree(self.path, ignore_errors=True)
            self.held = False


def check_creatable(target, option):
    """OutputError unless target's nearest existing ancestor is a writable directory."""
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"{option}: cannot create {target}: {parent} is a file")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise OutputError(f"{option}: {parent} is not writable; choose a writable "
                                  "location")
            return


def remove_created(created):
    """Remove directories made on the way (innermost first), leaving any a user filled."""
    for p in reversed(created):
        try:
            p.rmdir()
        except OSError:
            pass


def claim(target, option):
    """Create target's missing parents and take its lock: (the parents created, the Lock);
    on failure, remove what it created and raise OutputError."""
    created = []
    try:
        for p in missing_parents(target):
            p.mkdir()
            created.append(p)
    except OSError as exc:
        remove_created(created)
        raise OutputError(f"{option}: cannot create {exc.filename}: {exc.strerror}") from None
    lock = Lock(target)
    try:
        lock.acquire()
    except OutputError:
        remove_created(created)
        raise
    return created, lock


class StagedOutput:
    """Write into `stage`, then `commit()` moves it to `target`; `discard()` (also on any
    exception when used as a context manager) removes everything this created.

    kind: "directory" (a run's output) or "file" (a single report).
    """

    def __init__(self, out, overwrite, option="--out", kind="directory"):
        self.target = resolve_out(out, option)
        self.option, self.kind, self.overwrite = option, kind, overwrite
        self.created_parents = []
        self.lock = None
        self.stage = None
        self._check()

    def _check(self):
        t = self.target
        if self.kind == "directory" and t.exists() and not t.is_dir():
            raise OutputError(f"{self.option}: {t} exists and is not a directory; choose "
                              "another path")
        if self.kind == "file" and t.is_dir():
            raise OutputError(f"{self.option}: {t} is a directory; name a file")
        if self.kind == "directory" and t.exists() and any(t.iterdir()):
            if not self.overwrite:
                raise OutputError(f"{self.option}: {t} is not empty; pass --overwrite to "
                                  "replace an earlier baxter-nash output")
            if not is_ours(t):
                raise OutputError(f"{self.option}: {t} was not written by baxter-nash (no "
                                  f"{MARKER} in it); --overwrite replaces only its own "
                                  "outputs, so choose another directory")
        if self.kind == "file" and t.exists() and not self.overwrite:
            raise OutputError(f"{self.option}: {t} exists; pass --overwrite to replace it")
        check_creatable(t, self.option)

    def __enter__(self):
        self.created_parents, self.lock = claim(self.target, self.option)
        prefix = f".{self.target.name}.partial-"
        if self.kind == "directory":
            self.stage = Path(tempfile.mkdtemp(prefix=prefix, dir=self.target.parent))
            umask = os.umask(0)
            os.umask(umask)
            self.stage.chmod(0o777 & ~umask)
            (self.stage / MARKER).write_text(json.dumps({"schema": MARKER_SCHEMA}) + "\n")
        else:
            fd, name = tempfile.mkstemp(prefix=prefix, dir=self.target.parent)
            os.close(fd)
            self.stage = Path(name)
        return self

    def commit(self):
        """Move the staged output into place (replacing an earlier output of ours)."""
        t = self.target
        if self.kind == "directory" and t.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{t.name}.old-", dir=t.parent))
            os.replace(t, trash / t.name)
            os.replace(self.stage, t)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(self.stage, t)
        self.stage = None
        self.created_parents = []
        self.lock.release()

    def discard(self):
        if self.stage is not None:
            if self.stage.is_dir():
                shutil.rmtree(self.stage, ignore_errors=True)
            else:
                self.stage.unlink(missing_ok=True)
            self.stage = None
        if self.lock is not None:
            self.lock.release()
        remove_created(self.created_parents)
        self.created_parents = []

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None or self.stage is not None:
            self.discard()
        return False
