"""The on-disk model cache: compiled chains as JSON, so a repeated call never imports yourdfpy.

The only module that writes files. Entries live in ``$SCREW_CACHE_DIR``, else ``$XDG_CACHE_HOME/screw``, else
``~/.cache/screw``; ``SCREW_NO_CACHE=1`` (or ``--no-cache``) bypasses it.

An entry is used only when everything it records matches the request, and it is then checked as if it came from
a stranger:

- its file name is a hash of the request (see :func:`key`), but the name is never trusted: the entry itself
  records the digest of the URDF bytes it was built from, the request (base, tip, default tip, source name), the
  package version, a digest of the code that builds chains (:func:`code_digest`) and the digest of its own
  payload, and each must equal what the caller has;
- its payload is validated against the invariants of a :class:`~screwcli.chain.Chain` (:func:`check_payload`):
  shapes and counts, finite numbers, unit axes, a rigid ``home``, variable indices in range, known joint kinds;
- any exception while reading it means "rebuild", never an error; only regular files no larger than
  :data:`MAX_ENTRY` are opened, without following symlinks, and never a FIFO or a device;
- the directory is used only if it is no symlink, belongs to the user and is writable by nobody else, and no
  directory above it can be changed by another user (owned by the user or root, not writable by others unless
  sticky, as ``/tmp``); otherwise the cache is off for the run, with one warning (:class:`CacheWarning`).

What a cache cannot defend: someone who can write to the directory as you can also write a consistent entry.
Writes go to a temporary file renamed into place (removed if the write fails or is interrupted), so
concurrent writers and interrupted runs never leave a half-written entry (the command line's signal handlers
also wait for :func:`put` to return). JSON, not pickle: reading an entry can
never run code.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import math
import os
import stat
import threading
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import __version__
from .chain import Chain

FORMAT = 2
MAX_ENTRY = 64 * 1024 * 1024  # bytes; an entry of a 10,000-joint chain is about 10 MB
KINDS = ("revolute", "continuous", "prismatic")
TOL = 1e-9  # unit axes and rigid poses, as built: a product of rigid transforms is orthogonal to a few eps
# The modules whose code decides what a chain is: an edit of any of them must miss every older entry.
CODE = ("model/loader.py", "model/chain.py", "model/cache.py", "model/parse.py", "model/source.py", "_array.py")

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_DIR_FD = os.open in os.supports_dir_fd and os.rename in os.supports_dir_fd and os.unlink in os.supports_dir_fd


class CacheWarning(UserWarning):
    """The cache directory is not safe to use (another user could change it); the run goes on without it."""


class Key(NamedTuple):
    """One request for a chain: the URDF's digest and what was asked of it."""

    digest: str  # sha256 of the URDF bytes
    base: str | None
    tip: str | None
    default_tip: str | None
    label: str  # the robot name or the path as given

    @property
    def request(self) -> list:
        return [self.base, self.tip, self.default_tip, self.label]

    @property
    def name(self) -> str:
        """The entry's file name (without ``.json``)."""
        text = json.dumps([FORMAT, __version__, code_digest(), self.digest, *self.request])
        return hashlib.sha256(text.encode()).hexdigest()[:40]

    def __str__(self) -> str:
        return self.name


def directory() -> Path:
    """Where entries are kept."""
    env = os.environ.get("SCREW_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "screw"


def enabled(flag: bool | None = None) -> bool:
    """Whether to use the cache: ``flag`` if given, else on unless ``SCREW_NO_CACHE`` is set to a true value."""
    if flag is not None:
        return bool(flag)
    return os.environ.get("SCREW_NO_CACHE", "").strip().lower() in ("", "0", "false", "no")


def key(digest: str, base: str | None, tip: str | None, default_tip: str | None, label: str = "") -> Key:
    """The request for one compiled chain, as :func:`get` and :func:`put` take it."""
    return Key(digest, base, tip, default_tip, label)


_code: str | None = None


def code_digest() -> str:
    """sha256 over the source files in :data:`CODE`, read once per process (about 50 us)."""
    global _code
    if _code is None:
        h = hashlib.sha256()
        here = Path(__file__).resolve().parent.parent  # screwcli/
        for name in CODE:
            try:
                h.update(name.encode() + b"\0" + (here / name).read_bytes() + b"\0")
            except OSError:  # no source next to the bytecode: the version alone must do
                h.update(name.encode() + b"\0?\0")
        _code = h.hexdigest()
    return _code


# ---------------------------------------------------------------------------------------------- the directory
_warned: set[str] = set()


def _warn(d: Path, why: str) -> None:
    if str(d) not in _warned:
        _warned.add(str(d))
        warnings.warn(f"model cache {d} not used: {why}; fix it or set SCREW_CACHE_DIR", CacheWarning, stacklevel=3)


def _unsafe_ancestor(d: Path, uid: int) -> str | None:
    """Why a directory above ``d`` lets another user replace ``d``, or None."""
    try:
        real = Path(os.path.realpath(d.parent))
    except (OSError, ValueError):
        return "its parent cannot be resolved"
    for p in (real, *real.parents):
        try:
            st = os.stat(p)
        except OSError:
            return f"{p} cannot be examined"
        if st.st_uid not in (uid, 0):
            return f"{p} belongs to another user (uid {st.st_uid})"
        if st.st_mode & stat.S_IWOTH and not st.st_mode & stat.S_ISVTX:
            return f"{p} is writable by every user"
    return None


@contextlib.contextmanager
def _opened(create: bool):
    """A file descriptor of the cache directory if it is safe to use (else None); created if ``create``."""
    d = directory()
    try:
        fd = os.open(d, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _NOFOLLOW | _CLOEXEC)
    except FileNotFoundError:
        if not create:
            yield None
            return
        try:
            os.makedirs(d, mode=0o700, exist_ok=True)
            fd = os.open(d, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _NOFOLLOW | _CLOEXEC)
        except OSError:
            yield None
            return
    except OSError as e:
        if e.errno in (errno.ELOOP, errno.ENOTDIR) and os.path.islink(d):
            _warn(d, "it is a symbolic link (point SCREW_CACHE_DIR at the real directory)")
        yield None
        return
    try:
        why = _untrusted(d, fd)
        if why:
            _warn(d, why)
            yield None
        else:
            yield fd
    finally:
        os.close(fd)


_trusted: set[str] = set()


def _untrusted(d: Path, fd: int) -> str | None:
    if not hasattr(os, "geteuid"):
        return None
    uid = os.geteuid()
    st = os.fstat(fd)
    if not stat.S_ISDIR(st.st_mode):
        return "it is not a directory"
    if st.st_uid != uid:
        return f"it belongs to another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"it is writable by other users (mode {stat.S_IMODE(st.st_mode):o}; chmod go-w {d})"
    if str(d) not in _trusted:
        why = _unsafe_ancestor(d, uid)
        if why:
            return why
        _trusted.add(str(d))
    return None


# ---------------------------------------------------------------------------------------------- reading
def _read(fd_dir: int | None, name: str) -> bytes | None:
    """The bytes of one regular file of at most MAX_ENTRY bytes, opened without following a symlink."""
    flags = os.O_RDONLY | _NOFOLLOW | _CLOEXEC | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(name, flags, dir_fd=fd_dir) if fd_dir is not None else os.open(directory() / name, flags)
    except OSError:
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_ENTRY:
            return None
        if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
            return None
        chunks, size = [], 0
        while size <= MAX_ENTRY:
            b = os.read(fd, min(1 << 20, MAX_ENTRY + 1 - size))
            if not b:
                break
            chunks.append(b)
            size += len(b)
        return None if size > MAX_ENTRY else b"".join(chunks)
    finally:
        os.close(fd)


def _no_constants(name: str):
    raise ValueError(f"{name} in a cache entry")


def payload_digest(chain: dict) -> str:
    """sha256 of the chain's canonical JSON (sorted keys, no white space)."""
    text = json.dumps(chain, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def get(k: Key) -> Chain | None:
    """The cached chain for ``k``, or None when absent, unreadable, corrupt, built from something else, or unsafe."""
    try:
        with _opened(create=False) as fd:
            if fd is None and _DIR_FD:
                return None
            data = _read(fd, f"{k.name}.json")
        if data is None:
            return None
        entry = json.loads(data.decode("utf-8"), parse_constant=_no_constants)
        if not isinstance(entry, dict) or not isinstance(entry.get("chain"), dict):
            return None
        expected = {"format": FORMAT, "version": __version__, "code": code_digest(), "urdf": k.digest,
                    "request": k.request}
        if any(entry.get(f) != v for f, v in expected.items()):
            return None
        if entry.get("payload") != payload_digest(entry["chain"]):
            return None
        check_payload(entry["chain"])
        chain = Chain.from_dict(entry["chain"])
        req_base, req_tip = k.base, k.tip
        if (req_base is not None and chain.base != req_base) or (req_tip is not None and chain.tip != req_tip):
            return None
        return chain
    except Exception:  # noqa: BLE001 - whatever is wrong with an entry, it is rebuilt
        return None


# ---------------------------------------------------------------------------------------------- writing
def put(k: Key, chain: Chain) -> None:
    """Store ``chain`` under ``k``; failing to write (read-only disk, no home, unsafe directory) is never an error."""
    try:
        d = chain.to_dict()
        entry = {"format": FORMAT, "version": __version__, "code": code_digest(), "urdf": k.digest,
                 "request": k.request, "payload": payload_digest(d), "chain": d}
        data = json.dumps(entry, allow_nan=False).encode("utf-8")
    except ValueError:  # a non-finite number: never cached
        return
    if len(data) > MAX_ENTRY:
        return
    name = f"{k.name}.json"
    with _opened(create=True) as fd:
        if fd is None and _DIR_FD:
            return
        _write(fd, name, data)


def _write(fd_dir: int | None, name: str, data: bytes) -> None:
    where = (lambda n: {"dir_fd": fd_dir}) if fd_dir is not None else (lambda n: {})
    path = (lambda n: n) if fd_dir is not None else (lambda n: str(directory() / n))
    tmp = f".{name}.{os.getpid()}.{threading.get_ident()}.{os.urandom(4).hex()}.tmp"
    try:
        fd = os.open(path(tmp), os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC, 0o600, **where(tmp))
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        if fd_dir is not None:
            os.replace(tmp, name, src_dir_fd=fd_dir, dst_dir_fd=fd_dir)
        else:
            os.replace(path(tmp), path(name))
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(path(tmp), **where(tmp))
        if not isinstance(e, OSError):
            raise


# ---------------------------------------------------------------------------------------------- validation
def check_payload(d: dict) -> None:
    """Raise ValueError unless ``d`` (a :meth:`Chain.to_dict`) holds the invariants of a chain the loader builds.

    Counts agree (n variables, m joints, L links), every number is finite, axes are unit vectors, ``home`` and
    each link pose are rigid, link 0 is the base at the identity and the last link is the tip at ``home``,
    joints connect consecutive links (child first where the chain climbs them, ``reversed``), each joint sits on
    its child link's origin, variable indices are in range
    and each variable is driven by a joint of its own kind, continuous variables have no position limits, and each
    joint and variable is the one of that name in the URDF's tree (kind, parent, child).
    """

    def strings(x, what, count=None):
        if not isinstance(x, list) or not all(isinstance(s, str) for s in x) or (count is not None and len(x) != count):
            raise ValueError(f"{what}: not a list of {count if count is not None else ''} strings")
        return x

    def real(x, what):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ValueError(f"{what}: not a finite number")
        return float(x)

    def rigid(a, what):
        R = a[..., :3, :3]
        eye = np.eye(3)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{what}: not finite")
        if np.max(np.abs(np.swapaxes(R, -1, -2) @ R - eye), initial=0.0) > TOL or np.any(np.linalg.det(R) < 0):
            raise ValueError(f"{what}: not a rotation")
        if not np.array_equal(a[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], a[..., 3, :].shape)):
            raise ValueError(f"{what}: last row is not 0 0 0 1")

    for f in ("robot", "source", "base", "tip", "root"):
        if not isinstance(d[f], str):
            raise ValueError(f"{f}: not a string")
    names = strings(d["joint_names"], "joint_names")
    n = len(names)
    if len(set(names)) != n:
        raise ValueError("joint_names: not unique")
    kinds = strings(d["variable_kinds"], "variable_kinds", n)
    if any(k not in KINDS for k in kinds):
        raise ValueError("variable_kinds: unknown kind")
    limits = d["limits"]
    if not isinstance(limits, list) or len(limits) != n:
        raise ValueError("limits: wrong count")
    for i, lim in enumerate(limits):
        if not isinstance(lim, list) or len(lim) != 4:
            raise ValueError("limits: not four values")
        vals = [None if x is None else real(x, "limits") for x in lim]
        if kinds[i] == "continuous" and (vals[0] is not None or vals[1] is not None):
            raise ValueError("limits: a continuous joint with position limits")
        if vals[0] is not None and vals[1] is not None and vals[0] > vals[1]:
            raise ValueError("limits: lower above upper")
    links = strings(d["links"], "links")
    L = len(links)
    if L < 1 or links[0] != d["base"] or links[-1] != d["tip"]:
        raise ValueError("links: do not run from base to tip")
    homes = np.asarray(d["link_homes"], dtype=float)
    home = np.asarray(d["home"], dtype=float)
    if homes.shape != (L, 4, 4) or home.shape != (4, 4):
        raise ValueError("link_homes or home: wrong shape")
    rigid(homes, "link_homes")
    rigid(home, "home")
    if not np.array_equal(homes[0], np.eye(4)) or not np.array_equal(homes[-1], home):
        raise ValueError("link_homes: base is not the identity or tip is not home")
    depths = d["link_depths"]
    if not isinstance(depths, list) or len(depths) != L or any(type(x) is not int for x in depths):
        raise ValueError("link_depths: wrong count or type")
    joints = d["joints"]
    if not isinstance(joints, list):
        raise ValueError("joints: not a list")
    m = len(joints)
    if depths[0] != 0 or depths[-1] != m or any(b - a not in (0, 1) for a, b in zip(depths, depths[1:], strict=False)):
        raise ValueError("link_depths: not a count of the joints along the links")
    used = set()
    for i in range(1, L):
        if depths[i] == depths[i - 1]:
            continue
        j = joints[depths[i - 1]]
        if not isinstance(j, list) or len(j) != 11:
            raise ValueError("joints: not eleven fields")
        name, kind, axis, point, parent, child, var, mult, off, mimic, climbed = j
        strings([name, kind, parent, child], "joint")
        if type(climbed) is not bool:
            raise ValueError(f"joint {name!r}: reversed is not a bool")
        ends = (links[i], links[i - 1]) if climbed else (links[i - 1], links[i])
        if kind not in KINDS or (parent, child) != ends:
            raise ValueError(f"joint {name!r}: unknown kind, or not between consecutive links")
        a = np.array([real(x, "axis") for x in axis]) if isinstance(axis, list) and len(axis) == 3 else None
        p = np.array([real(x, "point") for x in point]) if isinstance(point, list) and len(point) == 3 else None
        if a is None or p is None or abs(np.linalg.norm(a) - 1.0) > TOL:
            raise ValueError(f"joint {name!r}: axis or point malformed, or axis not a unit vector")
        if not np.array_equal(p, homes[i - 1 if climbed else i, :3, 3]):
            raise ValueError(f"joint {name!r}: not at its child link's origin")
        if type(var) is not int or not 0 <= var < n:
            raise ValueError(f"joint {name!r}: variable index out of range")
        real(mult, "multiplier")
        real(off, "offset")
        if (kind == "prismatic") != (kinds[var] == "prismatic"):
            raise ValueError(f"joint {name!r}: its kind differs from its variable's")
        if mimic is None:
            if names[var] != name or kinds[var] != kind or mult != 1.0 or off != 0.0:
                raise ValueError(f"joint {name!r}: not its own variable")
        elif not isinstance(mimic, str):
            raise ValueError(f"joint {name!r}: mimic is not a name")
        used.add(var)
    if used != set(range(n)):
        raise ValueError("variables: some are driven by no joint")
    tree = d["tree"]
    if not isinstance(tree, list):
        raise ValueError("tree: not a list")
    whole = {}
    for t in tree:
        strings(t, "tree", 4)
        whole[t[0]] = tuple(t[1:])
    for j in joints:
        if whole.get(j[0]) != (j[1], j[4], j[5]):
            raise ValueError(f"joint {j[0]!r}: not as in the URDF's tree")
    if any(whole.get(v, (None,))[0] != k for v, k in zip(names, kinds, strict=True)):
        raise ValueError("variables: not as in the URDF's tree")
    all_links = strings(d["all_links"], "all_links")
    if not set(links) <= set(all_links) or d["root"] not in all_links:
        raise ValueError("all_links: does not hold the chain's links and root")
