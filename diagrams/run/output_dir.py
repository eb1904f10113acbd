"""Output locations that never destroy a user's files and never leave half a result.

A run writes into a hidden sibling directory, marks it as this tool's output with the
list of every file it wrote, and moves it into place only at the end. `--overwrite`
replaces only a directory that carries this tool's marker, and within it only the files
the marker lists: anything else in it (a user's notes, a folder) is moved into the new
output unchanged. A single-file report is replaced only if it is an earlier report of
this tool (its JSON schema). A lock next to the output makes a second run into the same
place fail at once instead of racing. Everything created on the way (parent directories,
the staging directory, the lock) is removed if the run fails or is interrupted.
"""

from __future__ import annotations

import fnmatch
import json
import os
import shutil
import tempfile
from pathlib import Path

MARKER = ".baxter-nash-output"
MARKER_SCHEMA = "baxter-nash/output/2"
OLD_MARKER_SCHEMA = "baxter-nash/output/1"


class OutputError(Exception):
    """An output location cannot be used; the message names it and the fix."""


def resolve_out(out, option):
    if out is None or str(out).strip() == "":
        raise OutputError(f"{option}: empty path; name a directory to write into")
    return Path(out).expanduser().resolve()


def read_marker(path):
    """The marker of a directory this tool wrote, or None."""
    try:
        marker = json.loads((Path(path) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    return marker if isinstance(marker, dict) else None


def is_ours(path):
    """Whether `path` is a directory this tool wrote (it carries the marker)."""
    marker = read_marker(path)
    return marker is not None and marker.get("schema") in (MARKER_SCHEMA, OLD_MARKER_SCHEMA)


def tree(path):
    """Every file (and empty directory) under path, as sorted relative POSIX paths."""
    root = Path(path)
    found = []
    for dirpath, dirnames, filenames in os.walk(root):
        rel = Path(dirpath).relative_to(root)
        found += [(rel / f).as_posix() for f in filenames]
        if not dirnames and not filenames and rel != Path("."):
            found.append(rel.as_posix() + "/")
    return sorted(found)


def owned(relpath, files):
    """Whether a marker's file list names relpath: an entry ending in / owns its subtree,
    one with * is a pattern (fnmatch)."""
    return relpath in files or any(f.endswith("/") and relpath.startswith(f)
                                   or "*" in f and fnmatch.fnmatchcase(relpath, f)
                                   for f in files)


def split_files(path, option):
    """(this tool's files, the user's) in an earlier output of ours, by its marker's
    list. OutputError for a marker without a file list (an earlier version's)."""
    marker = read_marker(path)
    if marker.get("schema") == OLD_MARKER_SCHEMA or not isinstance(marker.get("files"), list):
        raise OutputError(f"{option}: {path} was written by an earlier baxter-nash that kept no "
                          "list of its files, so --overwrite cannot tell them from yours; "
                          "remove it yourself or choose another directory")
    files = set(marker["files"])
    ours, theirs = [], []
    for f in tree(path):
        (ours if owned(f, files) else theirs).append(f)
    return ours, theirs


def user_files(path, option):
    """The files in an earlier output of ours that its marker does not list: a user's."""
    return split_files(path, option)[1]


def remove_owned(path, option):
    """Remove what this tool wrote in an earlier output of ours, and the folders that
    leaves empty; returns the user's files, which stay."""
    ours, theirs = split_files(path, option)
    for rel in ours:
        target = Path(path) / rel.rstrip("/")
        target.rmdir() if rel.endswith("/") else target.unlink()
    for dirpath, _, _ in sorted(os.walk(path), key=lambda w: -len(w[0])):
        if Path(dirpath) != Path(path) and not any(Path(dirpath).iterdir()):
            Path(dirpath).rmdir()
    return theirs


def write_marker(directory, files, **extra):
    """The marker naming `files` (relative paths, itself included) as this tool's."""
    entries = sorted(set(files) | {MARKER})
    (Path(directory) / MARKER).write_text(
        json.dumps(dict(schema=MARKER_SCHEMA, files=entries, **extra), indent=1) + "\n")


def _umask():
    umask = os.umask(0)
    os.umask(umask)
    return umask


def file_mode():
    """The mode a new file gets under the process's umask (tempfile makes 0600)."""
    return 0o666 & ~_umask()


def dir_mode():
    """The mode a new directory gets under the process's umask (mkdtemp makes 0700)."""
    return 0o777 & ~_umask()


def report_schema(path):
    """The schema of a JSON report file, or None."""
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return data.get("schema") if isinstance(data, dict) else None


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
                    raise OutputError(f"{self.target}: another baxter-nash process is "
                                      "writing it; wait for it or choose another output") \
                        from None
                shutil.rmtree(self.path, ignore_errors=True)
        raise OutputError(f"{self.target}: another baxter-nash process keeps taking it; "
                          "wait for it or choose another output")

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
    except OSError as exc:
        remove_created(created)
        raise OutputError(f"{option}: cannot write into {target.parent}: {exc.strerror}; "
                          "choose a writable location") from None
    return created, lock


class StagedOutput:
    """Write into `stage`, then `commit()` moves it to `target`; `discard()` (also on any
    exception when used as a context manager) removes everything this created.

    kind: "directory" (a run's output) or "file" (a single report, whose JSON `schema`
    starts with `schema`: only such a file is replaced). After commit, `kept` lists the
    user's files carried over from the earlier output.
    """

    def __init__(self, out, overwrite, option="--out", kind="directory", schema=None):
        self.target = resolve_out(out, option)
        self.option, self.kind, self.overwrite, self.schema = option, kind, overwrite, schema
        self.created_parents = []
        self.lock = None
        self.stage = None
        self.kept = []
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
            user_files(t, self.option)          # refuses an earlier version's output now
        if self.kind == "file" and t.exists():
            if not self.overwrite:
                raise OutputError(f"{self.option}: {t} exists; pass --overwrite to replace it")
            found = report_schema(t)
            if self.schema and not (isinstance(found, str) and found.startswith(self.schema)):
                raise OutputError(f"{self.option}: {t} is not an earlier report of this tool "
                                  f"(no schema {self.schema}...); --overwrite replaces only "
                                  "those, so choose another file")
        check_creatable(t, self.option)

    def __enter__(self):
        self.created_parents, self.lock = claim(self.target, self.option)
        prefix = f".{self.target.name}.partial-"
        try:
            if self.kind == "directory":
                self.stage = Path(tempfile.mkdtemp(prefix=prefix, dir=self.target.parent))
                self.stage.chmod(dir_mode())
            else:
                fd, name = tempfile.mkstemp(prefix=prefix, dir=self.target.parent)
                os.close(fd)
                self.stage = Path(name)
                self.stage.chmod(file_mode())
        except OSError as exc:
            self.discard()
            raise OutputError(f"{self.option}: cannot write into {self.target.parent}: "
                              f"{exc.strerror}; choose a writable location") from None
        return self

    def commit(self):
        """Move the staged output into place, replacing an earlier output of ours and
        carrying the user's files in it over unchanged."""
        t = self.target
        if self.kind == "directory":
            write_marker(self.stage, tree(self.stage))
            if t.exists():
                self._replace_keeping_user_files()
            else:
                os.replace(self.stage, t)
        else:
            os.replace(self.stage, t)
        self.stage = None
        self.created_parents = []
        self.lock.release()

    def _replace_keeping_user_files(self):
        t = self.target
        self.kept = user_files(t, self.option)
        clash = [f for f in self.kept if os.path.lexists(self.stage / f.rstrip("/"))]
        if clash:
            raise OutputError(f"{self.option}: your file {t / clash[0]} has the name of an "
                              "output; rename it (nothing was changed)")
        trash = Path(tempfile.mkdtemp(prefix=f".{t.name}.old-", dir=t.parent))
        os.replace(t, trash / t.name)
        os.replace(self.stage, t)
        for f in self.kept:
            dest = t / f.rstrip("/")
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(trash / t.name / f.rstrip("/"), dest)
        shutil.rmtree(trash, ignore_errors=True)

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
