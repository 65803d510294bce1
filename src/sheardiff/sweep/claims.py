"""Claims: which sweep is computing which point of a shared results store.

Several sweeps (processes, hosts) may run over one store at the same time. Before a sweep
submits a point it creates ``<store>/claims/<key>.json`` with ``O_CREAT | O_EXCL`` (atomic:
exactly one creator wins, also on NFS v3+), holding its owner ``{"key", "host", "pid",
"sweep_id", "claimed_at"}``. The file's mtime is the owner's heartbeat: a background thread of
the owning client touches every claim it holds every ``heartbeat_s`` (default
``timeout_s / 4``) while the point runs. The claim is removed after the result (or the
failure record) has been written, so "claim gone and run file present" means done.

A claim has expired, and may be taken over, when its heartbeat is older than ``timeout_s``
(default :data:`DEFAULT_CLAIM_TIMEOUT_S`) or when its owner runs on this host and its pid is
no longer alive (a sweep killed with ``kill -9`` is taken over at once on its own host).
Taking over renames the expired claim to a unique name, checks that the renamed file is the
one judged expired (same inode and mtime; if not, a live claim was moved and is put back),
deletes it, and creates a new claim with ``O_EXCL``. Two sweeps that judge the same claim
expired at the same instant can, in a window of microseconds, both win: that point is then
computed twice (the store stays consistent; the second result replaces the first).

Keys come from :func:`sheardiff.store.run_key` (through :func:`sheardiff.sweep.plan`); this
module never builds them.
"""
from __future__ import annotations

import json
import os
import socket
import threading
import time
import uuid
from pathlib import Path

#: A claim whose heartbeat (mtime) is older than this has expired. [s]
DEFAULT_CLAIM_TIMEOUT_S = 120.0

FREE, LIVE, EXPIRED = "free", "live", "expired"


def pid_alive(pid: int) -> bool:
    """True if a process ``pid`` exists on this host (``PermissionError`` counts as alive)."""
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except (OSError, ValueError, OverflowError):
        return False
    return True


class Claims:
    """The claims one sweep holds in one store, with their heartbeat thread.

    Parameters
    ----------
    store : a :class:`sheardiff.store.Store`. [-]
    sweep_id : identifier of the owning sweep (default: random hex). [-]
    timeout_s : heartbeat age after which a claim expires; > 0. [s]
    heartbeat_s : interval of the heartbeat (default ``timeout_s / 4``); > 0. [s]

    Use as a context manager: entering starts the heartbeat thread, leaving stops it and
    removes every claim still held.
    """

    def __init__(self, store, sweep_id: str | None = None, timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S,
                 heartbeat_s: float | None = None):
        from sheardiff.params import ParameterError

        if not timeout_s > 0:
            raise ParameterError(f"claim timeout_s must be > 0 seconds; got {timeout_s}")
        heartbeat_s = timeout_s / 4.0 if heartbeat_s is None else float(heartbeat_s)
        if not heartbeat_s > 0:
            raise ParameterError(f"claim heartbeat_s must be > 0 seconds; got {heartbeat_s}")
        self.store = store
        self.dir = Path(store.claims_dir)
        self.sweep_id = sweep_id or uuid.uuid4().hex[:12]
        self.host = socket.gethostname()
        self.pid = os.getpid()
        self.timeout_s = float(timeout_s)
        self.heartbeat_s = heartbeat_s
        self._held: set[str] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- identity
    def owner(self) -> dict:
        return {"host": self.host, "pid": self.pid, "sweep_id": self.sweep_id}

    def _path(self, key: str) -> Path:
        return self.store.claim_path(key)

    def _is_ours(self, info: dict | None) -> bool:
        return bool(info) and info.get("sweep_id") == self.sweep_id and info.get("host") == self.host \
            and info.get("pid") == self.pid

    @staticmethod
    def _read(path: Path) -> dict | None:
        try:
            info = json.loads(path.read_text())
        except (OSError, ValueError, UnicodeDecodeError):
            return None  # gone, or created a moment ago and not yet written
        return info if isinstance(info, dict) else None

    @property
    def held(self) -> set[str]:
        with self._lock:
            return set(self._held)

    # -- state of a claim
    def inspect(self, key: str) -> tuple[str, dict | None, str]:
        """``(state, owner info or None, why)`` of the claim on ``key``: ``"free"`` (no claim),
        ``"live"`` or ``"expired"``."""
        state, info, why, _ = self._inspect(self._path(key))
        return state, info, why

    def _inspect(self, path: Path):
        try:
            st = path.stat()
        except FileNotFoundError:
            return FREE, None, "no claim", None
        info = self._read(path)
        age = time.time() - st.st_mtime
        if info and info.get("host") == self.host and "pid" in info and not pid_alive(info["pid"]):
            return EXPIRED, info, f"owner pid {info['pid']} on {self.host} is not running", st
        if age > self.timeout_s:
            return EXPIRED, info, f"heartbeat {age:.0f} s old (timeout {self.timeout_s:g} s)", st
        return LIVE, info, f"heartbeat {age:.0f} s old", st

    # -- taking and giving back
    def try_claim(self, key: str) -> bool:
        """Claim ``key`` for this sweep; ``False`` if a live owner holds it."""
        path = self._path(key)
        self.dir.mkdir(parents=True, exist_ok=True)
        for _ in range(4):
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                state, info, _, st = self._inspect(path)
                if state == LIVE:
                    return False
                if state == EXPIRED and not self._break(path, st):
                    return False
                continue  # FREE (released meanwhile) or broken: create again
            try:
                record = dict(self.owner(), key=key, claimed_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
                os.write(fd, json.dumps(record).encode())
            finally:
                os.close(fd)
            with self._lock:
                self._held.add(key)
            return True
        return False

    def _break(self, path: Path, st) -> bool:
        """Remove the expired claim ``path`` (as seen in ``st``); ``False`` if it was renewed."""
        grave = path.with_name(f".{path.name}.expired-{uuid.uuid4().hex[:8]}")
        try:
            os.rename(path, grave)
        except FileNotFoundError:
            return True  # released meanwhile
        try:
            gst = grave.stat()
            if (gst.st_ino, gst.st_mtime_ns) == (st.st_ino, st.st_mtime_ns):
                return True
            try:  # a live claim (renewed or new) was moved: put it back unless replaced already
                os.link(grave, path)
            except FileExistsError:
                pass
            return False
        finally:
            grave.unlink(missing_ok=True)

    def release(self, key: str) -> None:
        """Remove this sweep's claim on ``key`` (a claim taken over by another sweep is kept)."""
        with self._lock:
            self._held.discard(key)
        path = self._path(key)
        if self._is_ours(self._read(path)):
            path.unlink(missing_ok=True)

    def release_all(self) -> None:
        for key in self.held:
            self.release(key)

    def heartbeat(self) -> None:
        """Touch every claim held (its mtime is the heartbeat); forget claims taken over."""
        for key in self.held:
            path = self._path(key)
            if self._is_ours(self._read(path)):
                try:
                    os.utime(path)
                except FileNotFoundError:
                    pass
            else:
                with self._lock:
                    self._held.discard(key)

    # -- the heartbeat thread
    def _beat(self) -> None:
        while not self._stop.wait(self.heartbeat_s):
            try:
                self.heartbeat()
            except OSError:  # a store gone read-only: the claims expire, which is the right outcome
                pass

    def start(self) -> "Claims":
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._beat, name=f"sheardiff-claims-{self.sweep_id}",
                                            daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None

    def __enter__(self) -> "Claims":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
        self.release_all()


__all__ = ["Claims", "DEFAULT_CLAIM_TIMEOUT_S", "pid_alive", "FREE", "LIVE", "EXPIRED"]
