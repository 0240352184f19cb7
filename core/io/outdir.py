"""The output folder of `design`: checked before any work, written whole, swapped in at once.

Rules (docs/design.md, "Outputs and errors"):

* `check_out_dir` runs before the design starts.  --out must be a folder or not exist yet; its nearest
  existing ancestor must be a writable folder (not a file, not a dangling symlink); an existing folder
  must be empty or a CoordAsm design folder (its design.json has "format": "coordasm-design/...").  A
  folder of other files is refused: we never delete files we did not write.
* `write_out_dir` builds the new design in a staging folder ``.coordasm-tmp-*`` and commits it:
  - *folder swap* (the parent of --out is writable): the staging folder lives in the system temp dir when
    that is on the same filesystem as --out (else beside --out); files the user added to an earlier
    design folder (also inside a sub-folder it wrote, such as cnc/) are hard-linked into it, then it
    replaces --out with one atomic rename(2) (exchange with renameat2 when --out exists, falling back to two
    renames: --out is then briefly absent, never mixed).  The old folder is removed afterwards.
  - *in place* (only --out itself is writable, or the user put a folder or link there): the staging folder
    is inside --out; the old design.json is removed first, the files of the earlier design that the new one
    does not write are removed (cnc/part.step too; an emptied cnc/ with them), the new files are renamed in
    and design.json comes last, so a design.json present always matches its parts.
  SIGINT/SIGTERM are blocked during the commit, so an interrupted run leaves the old folder or the new one.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import shutil
import signal
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from core.errors import InputError

STAGING_PREFIX = ".coordasm-tmp-"
DESIGN_JSON = "design.json"
DESIGN_FORMAT_PREFIX = "coordasm-design/"
_RENAME_EXCHANGE = 2  # linux/fs.h


class OutDirError(InputError):
    """--out cannot be used; the message says why and what to do."""


@dataclass
class OutDirPlan:
    """What `check_out_dir` found.

    path:     --out, absolute.
    exists:   --out is an existing folder.
    previous: the files an earlier design wrote there (its design.json's "written" list), relative names.
    foreign:  entries of --out that no earlier design wrote (kept across the swap).
    swap:     the parent is writable, so the whole folder is swapped; else the files are replaced in place.
    """

    path: Path
    exists: bool
    previous: list[str] = field(default_factory=list)
    foreign: list[str] = field(default_factory=list)
    swap: bool = True


def _nearest_existing(p: Path) -> Path:
    q = p
    while not os.path.lexists(q):
        q = q.parent
    return q


def _earlier_design(out: Path) -> list[str] | None:
    """The "written" list of the CoordAsm design in `out`, or None when `out` holds no such design."""
    try:
        rec = json.loads((out / DESIGN_JSON).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(rec, dict) or not str(rec.get("format", "")).startswith(DESIGN_FORMAT_PREFIX):
        return None
    written = rec.get("written")
    names = [w for w in written if isinstance(w, str)] if isinstance(written, list) else []
    # only relative names inside the folder count (cnc/part.step too); anything else is not ours to delete
    return sorted({n for n in names if _inside(n)} | {DESIGN_JSON})


def _inside(name: str) -> bool:
    """name is a plain relative path below the folder: no root, no "..", no "." or empty parts."""
    parts = name.split("/")
    return not os.path.isabs(name) and all(q not in ("", ".", "..") for q in parts)


def _foreign(out: Path, entries: list[str], previous: list[str]) -> list[str]:
    """The entries of out that no earlier design wrote, as relative names; inside a sub-folder a design wrote
    (cnc/), the user's own entries there count one by one."""
    ours = set(previous)
    folders = {n.split("/")[0] for n in previous if "/" in n}
    foreign = []
    for e in entries:
        if e in folders and (out / e).is_dir() and not (out / e).is_symlink():
            foreign.extend(f"{e}/{c}" for c in sorted(os.listdir(out / e)) if f"{e}/{c}" not in ours)
        elif e not in ours:
            foreign.append(e)
    return foreign


def _writable(folder: Path) -> bool:
    """Can we create entries in `folder`?  Probed by making one (os.access says yes to root and ignores
    read-only mounts)."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=folder))
    except OSError:
        return False
    return True


def check_out_dir(out: str | os.PathLike) -> OutDirPlan:
    """Check --out before any work starts; raise OutDirError with one line naming the problem."""
    raw = str(out)
    if not raw.strip():
        raise OutDirError("--out is empty; give a folder path")
    p = Path(os.path.abspath(raw))
    if os.path.islink(p) and not p.exists():
        raise OutDirError(
            f"--out {raw} is a dangling symbolic link (to {os.readlink(p)}); remove it or give another folder"
        )
    if p.exists() and not p.is_dir():
        raise OutDirError(f"--out {raw} is a file, not a folder; give a folder path")
    anc = _nearest_existing(p.parent)
    if os.path.islink(anc) and not anc.exists():
        raise OutDirError(f"--out {raw}: {anc} is a dangling symbolic link; fix it or give another folder")
    if not anc.is_dir():
        raise OutDirError(f"--out {raw} lies below {anc}, which is a file, not a folder; give another path")
    parent_ok = _writable(anc)
    if not p.exists():
        if not parent_ok:
            raise OutDirError(f"--out {raw}: cannot create it, {anc} is not writable; give a folder you can write")
        return OutDirPlan(path=p, exists=False, swap=True)
    if not _writable(p):
        raise OutDirError(f"--out {raw} is not writable; give a folder you can write")
    entries = sorted(e.name for e in os.scandir(p) if not e.name.startswith(STAGING_PREFIX))
    previous = _earlier_design(p)
    if entries and previous is None:
        raise OutDirError(
            f"--out {raw} holds {len(entries)} entries but no CoordAsm design.json; give an empty "
            "or new folder (files CoordAsm did not write are never replaced)"
        )
    foreign = _foreign(p, entries, previous or [])
    swap = parent_ok
    if swap and any(not os.path.isfile(p / f) or os.path.islink(p / f) for f in foreign):
        swap = False  # a foreign folder or link cannot be hard-linked into the new folder: replace in place
    return OutDirPlan(
        path=p, exists=True, previous=[f for f in (previous or []) if _still_ours(p, f)], foreign=foreign, swap=swap
    )


def _still_ours(out: Path, name: str) -> bool:
    """An earlier design's file is still there, and not behind a sub-folder the user replaced by a link."""
    return (out / name).exists() and not ("/" in name and (out / name.split("/")[0]).is_symlink())


def _staging_root(plan: OutDirPlan) -> Path:
    """Where the staging folder goes: the system temp dir on --out's filesystem, else beside or inside --out."""
    if not plan.swap:
        return plan.path
    parent = plan.path.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.gettempdir())
    try:
        if os.stat(tmp).st_dev == os.stat(parent).st_dev and os.access(tmp, os.W_OK | os.X_OK):
            return tmp
    except OSError:
        pass
    return parent


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths on one filesystem (Linux renameat2); False when not supported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


class _SignalsBlocked:
    """Hold SIGINT/SIGTERM while the folder is committed, so no interruption leaves a half-swapped state."""

    SIGNALS = {signal.SIGINT, signal.SIGTERM}

    def __enter__(self):
        self.old = signal.pthread_sigmask(signal.SIG_BLOCK, self.SIGNALS)

    def __exit__(self, *exc):
        signal.pthread_sigmask(signal.SIG_SETMASK, self.old)


def _commit_swap(plan: OutDirPlan, stage: Path) -> None:
    out = plan.path
    mode = 0o777 & ~_umask()
    os.chmod(stage, mode)  # mkdtemp makes it 0700; a design folder gets the user's usual mode
    for name in plan.foreign:
        (stage / name).parent.mkdir(parents=True, exist_ok=True)  # a user's file in cnc/: cnc/ stays
        os.link(out / name, stage / name)
    if not plan.exists:
        os.rename(stage, out)
        return
    if _exchange(stage, out):
        shutil.rmtree(stage)  # now holds the old design
        return
    old = stage.with_name(stage.name + "-old")
    os.rename(out, old)
    os.rename(stage, out)
    shutil.rmtree(old)


def _commit_in_place(plan: OutDirPlan, stage: Path, names: list[str]) -> None:
    out = plan.path
    if (out / DESIGN_JSON).exists():
        os.remove(out / DESIGN_JSON)  # from here on the folder claims no design until the new one is complete
    for name in plan.previous:
        if name not in names and (out / name).exists():
            os.remove(out / name)
    for folder in {n.split("/")[0] for n in plan.previous if "/" in n}:
        if (out / folder).is_dir() and not os.listdir(out / folder):
            os.rmdir(out / folder)  # a sub-folder of ours (cnc/) the new design does not write
    for name in sorted(names, key=lambda n: n == DESIGN_JSON):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        os.replace(stage / name, out / name)
    shutil.rmtree(stage)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def write_out_dir(plan: OutDirPlan, build: Callable[[Path], list[str]]) -> list[str]:
    """Run `build(staging_folder) -> names written` and commit the folder as described above; returns the names.

    Nothing of the staging folder is left behind when `build` raises or the run is interrupted.
    """
    root = _staging_root(plan)
    root.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=root))
    try:
        names = build(stage)
        with _SignalsBlocked():
            if plan.swap:
                _commit_swap(plan, stage)
            else:
                _commit_in_place(plan, stage, names)
        return names
    finally:
        with _SignalsBlocked():
            shutil.rmtree(stage, ignore_errors=True)
            shutil.rmtree(stage.with_name(stage.name + "-old"), ignore_errors=True)


def replaced_note(plan: OutDirPlan, new_names: list[str]) -> str | None:
    """The one stderr line when an earlier design was replaced, else None."""
    if not plan.exists or not plan.previous:
        return None
    removed = [n for n in plan.previous if n not in new_names]
    return f"replaced an earlier design in {plan.path} (removed {len(removed)} files)"
