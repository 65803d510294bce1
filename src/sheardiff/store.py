"""Embedded results store: one self-describing netCDF file per run, a catalog DataFrame.

Layout of a store directory (no server, no database)::

    <store>/
      STORE.json            marker: layout version
      runs/<key>.nc         one complete run: ``Result.to_xarray()`` (inputs, outputs, MSD
                            curves) plus the store attributes ``store_key``,
                            ``store_code_version``, ``store_inputs_json``
      runs/<key>.sha256     SHA-256 of the bytes of runs/<key>.nc, in ``sha256sum`` format
                            (``cd runs && sha256sum -c *.sha256`` checks a store by hand)
      failed/<key>.json     one failed run: inputs, code version, error text
      quarantine/           run files and failure records found corrupt, truncated or
                            unreadable, each with a ``<name>.why.json`` note (reason, time)
      claims/<key>.json     points being computed by a live sweep (see sheardiff.sweep.claims)
      catalog.csv           a cache of :func:`open`, rebuilt from runs/ and failed/ whenever
                            they change; deleting it loses nothing

The run files are the source of truth. Every file is written atomically: a temporary file
in the same directory, flushed and ``fsync``-ed, then ``os.replace``-d onto its final name,
then the directory is ``fsync``-ed. A process killed at any moment (``kill -9`` included)
leaves either the complete old state or the complete new one; half-written temporaries
(``.*.tmp-*``) are never read and are swept by :meth:`Store.remove_stale_temporaries`.

Verification. A run is written in two atomic steps: first ``runs/<key>.nc`` (its SHA-256 is
computed from the temporary file before the rename), then ``runs/<key>.sha256``; an earlier
checksum of the same key is removed before the new run file replaces the old one. So a run
file always either has the checksum of its own bytes or no checksum at all; "no checksum" is
exactly the state a crash between the two writes leaves (or a store written before checksums
existed). Readers (:meth:`Store.catalog`, :meth:`Store.load`, planning via
:meth:`Store.is_complete`) compare the checksum; a file without one is opened and read in full,
and if that succeeds its checksum is written (it was fsync-ed before its rename, so it is
complete). A file that fails either check is reported with a :class:`CorruptRunWarning` naming
it, moved to ``quarantine/`` with a note why, and treated as missing, so the next sweep re-runs
its point. The catalog never holds a row without parameters (``phi`` and ``St`` or ``tau_p``).
The cached catalog trusts files whose size and mtime (and those of their checksums) are
unchanged since they were verified; ``sheardiff store verify`` re-reads everything.

A run's key is a readable prefix plus a hash of its complete, normalised inputs
(:class:`sheardiff.params.SimParams` with defaults filled in) and the code version
``sheardiff.__version__``: changing any input or the version gives a new key, so a second
sweep skips exactly the runs that are already complete for this code.
"""
from __future__ import annotations

import builtins
import hashlib
import json
import math
import os
import socket
import tempfile
import threading
import time
import traceback as _traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sheardiff.errors import StoreError

#: Version of the on-disk layout (bump when the layout changes). [-]
LAYOUT_VERSION = 1
RUNS_DIR = "runs"
FAILED_DIR = "failed"
QUARANTINE_DIR = "quarantine"
CLAIMS_DIR = "claims"
CHECKSUM_SUFFIX = ".sha256"
CATALOG_FILE = "catalog.csv"
MARKER_FILE = "STORE.json"
STATUS_COMPLETE = "complete"
STATUS_FAILED = "failed"
_FINGERPRINT_PREFIX = "# fingerprint="

#: Summary entries that are 3x3 tensors, flattened as ``name_ij`` (i, j = 1, 2, 3).
TENSOR_KEYS = ("T_ij", "T_ij_err", "collisional_stress", "D", "D_err", "D_green_kubo", "D_green_kubo_sym",
               "D_eq9", "D_eq9_corrected")
#: Columns that lead the catalog, in this order.
LEADING_COLUMNS = ("key", "status", "St", "phi", "e", "L", "seed", "collisions_per_particle")


class CorruptRunWarning(UserWarning):
    """A run file or failure record is corrupt, truncated or unreadable (it is quarantined)."""


class CorruptRunError(StoreError):
    """:meth:`Store.load` of a run whose file is corrupt (it has been quarantined)."""


# --------------------------------------------------------------------------- keys
def code_version() -> str:
    """The code version that enters every run key (``sheardiff.__version__``)."""
    from sheardiff import __version__

    return str(__version__)


def normalise_inputs(inputs: dict) -> dict:
    """Complete, validated, type-normalised input dict of a run (:meth:`RunSpec.key_inputs`).

    Every default is filled in (physics and run control), ints become floats where the
    parameter is a float, and with shear the dict carries ``St`` (not ``tau_p``), without shear
    ``tau_p`` (not ``St``); it can be fed back to ``sheardiff.simulate(**...)``. Options that do
    not change a result (``progress``, ``checkpoint``, ``checkpoint_every``) are dropped.
    Raises :class:`sheardiff.params.ParameterError` for an invalid point, before any work.
    """
    from sheardiff.spec import RunSpec

    return RunSpec.from_inputs(inputs).key_inputs()


def _canonical(value):
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(float(value))
    if isinstance(value, (np.floating,)):
        return _canonical(float(value))
    if isinstance(value, (np.integer,)):
        return int(value)
    return value


def run_key(inputs: dict, version: str | None = None) -> str:
    """Key of a run: readable prefix + 16 hex digits of SHA-256 of (inputs, code version).

    ``inputs`` is normalised first, so ``{"St": 1, "phi": 0.1}`` and the same point with
    every default spelled out give the same key.
    """
    full = normalise_inputs(inputs)
    version = code_version() if version is None else str(version)
    payload = json.dumps({k: _canonical(v) for k, v in sorted(full.items())} | {"__version__": version},
                         sort_keys=True)
    digest = hashlib.sha256(payload.encode()).hexdigest()[:16]
    St = full["St"] if "St" in full else full["tau_p"] * full["shear_rate"]
    prefix = f"St{St:g}_phi{full['phi']:g}_e{full['e']:g}_L{full['L']:g}_s{int(full['seed'])}"
    return f"{prefix}_{digest}"


# --------------------------------------------------------------------------- atomic IO
def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temp_path(final: Path) -> Path:
    fd, name = tempfile.mkstemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=final.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # ordinary file permissions, not mkstemp's 0600
    finally:
        os.close(fd)
    return Path(name)


def _commit(tmp: Path, final: Path) -> None:
    """fsync ``tmp``, rename it onto ``final`` atomically, fsync the directory."""
    with builtins.open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, final)
    _fsync_dir(final.parent)


def atomic_write(final: Path, writer) -> None:
    """Write ``final`` atomically: ``writer(tmp)`` fills a temp file in the same directory, which
    is then fsynced and renamed onto ``final``; on any error the temp file is removed."""
    final = Path(final)
    tmp = _temp_path(final)
    try:
        writer(tmp)
        _commit(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(final: Path, data: bytes) -> None:
    """Write ``data`` to ``final`` atomically."""
    atomic_write(final, lambda tmp: Path(tmp).write_bytes(data))


#: Every netCDF read and write of this process holds it: the HDF5 library under netCDF4 is not
#: thread-safe, and sweeps with threaded Dask workers (or two sweeps in one process) would
#: otherwise corrupt reads ("NetCDF: Can't open HDF5 attribute") and quarantine good run files.
NETCDF_LOCK = threading.RLock()


def _to_netcdf(dataset, path) -> None:
    with NETCDF_LOCK:
        dataset.to_netcdf(path, engine="netcdf4")


def _read_netcdf(path, attrs_only: bool = False):
    """The dataset at ``path`` loaded into memory (or only its attributes), under :data:`NETCDF_LOCK`."""
    import xarray as xr

    with NETCDF_LOCK, xr.open_dataset(path, engine="netcdf4") as ds:
        return dict(ds.attrs) if attrs_only else ds.load()


def atomic_write_netcdf(final: Path, dataset) -> None:
    """``dataset.to_netcdf`` (netCDF4 format) onto ``final`` atomically."""
    atomic_write(final, lambda tmp: _to_netcdf(dataset, tmp))


# --------------------------------------------------------------------------- flattening
def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def flatten_summary(summary: dict) -> dict:
    """One catalog row from a ``Result.summary()`` dict.

    ``inputs`` become plain columns (``St``, ``phi``, ...); the realised volume fraction is
    ``phi_realised``; 3x3 entries become ``name_ij`` (``T_ij_22``, ``D_22``, ``D_err_22``);
    length-3 vectors ``name_i``; anything else that is not a scalar is kept as JSON text.
    """
    row: dict = {}
    for k, v in (summary.get("inputs") or {}).items():
        row[k] = v
    for k, v in summary.items():
        if k == "inputs":
            continue
        name = "phi_realised" if k == "phi" else k
        arr = np.asarray(v, dtype=object) if isinstance(v, (list, tuple, np.ndarray)) else None
        if arr is None:
            row[name] = v
        elif arr.shape == (3, 3):
            for i in range(3):
                for j in range(3):
                    row[f"{name}_{i + 1}{j + 1}"] = _float_or_none(arr[i, j])
        elif arr.shape == (3,):
            for i in range(3):
                row[f"{name}_{i + 1}"] = _float_or_none(arr[i])
        else:
            row[name] = json.dumps(_jsonable(v))
    return row


def _float_or_none(x):
    if x is None:
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


# --------------------------------------------------------------------------- checksums
def sha256_file(path) -> str:
    """Hex SHA-256 of the bytes of the file at ``path``."""
    h = hashlib.sha256()
    with builtins.open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _checksum_line(digest: str, name: str) -> bytes:
    return f"{digest}  {name}\n".encode()  # the format of `sha256sum`


def _parse_checksum(text: str) -> str:
    digest = text.strip().split()[0].lower() if text.strip() else ""
    if len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
        raise ValueError(f"not a SHA-256 checksum line: {text[:80]!r}")
    return digest


def _same_file(a: os.stat_result, b: os.stat_result) -> bool:
    return (a.st_ino, a.st_dev, a.st_size, a.st_mtime_ns) == (b.st_ino, b.st_dev, b.st_size, b.st_mtime_ns)


def _utc_now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _missing(value) -> bool:
    if value is None:
        return True
    import pandas as pd  # (pandas on first use: a lone run's CLI writes its files without it)

    try:
        return bool(pd.isna(value))
    except (TypeError, ValueError):
        return False


def has_parameters(row: dict) -> bool:
    """True if a catalog row names its point: ``phi`` and ``St`` or ``tau_p`` are present."""
    return not _missing(row.get("phi")) and not (_missing(row.get("St")) and _missing(row.get("tau_p")))


@dataclass
class Problem:
    """One problem found in a store.

    Attributes
    ----------
    kind : ``"corrupt run"``, ``"bad failure record"`` or ``"orphan checksum"``. [-]
    file : the file, relative to the store. [-]
    reason : what is wrong. [-]
    action : what was done (``"moved to quarantine/..."``, ``"deleted"``, ``"left in place"``). [-]
    """

    kind: str
    file: str
    reason: str
    action: str = "left in place"

    def line(self) -> str:
        return f"{self.kind}: {self.file}: {self.reason} ({self.action})"


@dataclass
class VerifyReport:
    """What :meth:`Store.verify` checked and found.

    Attributes
    ----------
    n_runs : run files checked. [-]
    n_failures : failure records checked. [-]
    n_adopted : run files without a checksum that read fully (checksum written if repairing). [-]
    problems : every problem, one :class:`Problem` each. [-]
    """

    n_runs: int = 0
    n_failures: int = 0
    n_adopted: int = 0
    problems: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


# --------------------------------------------------------------------------- the store
class Store:
    """A results store directory (created on first use).

    Parameters
    ----------
    path : the store directory. [-]
    """

    def __init__(self, path):
        self.path = Path(path)
        self.runs_dir = self.path / RUNS_DIR
        self.failed_dir = self.path / FAILED_DIR
        self.quarantine_dir = self.path / QUARANTINE_DIR
        self.claims_dir = self.path / CLAIMS_DIR
        self.catalog_path = self.path / CATALOG_FILE

    # -- layout
    def create(self) -> "Store":
        """Create the directory layout (idempotent).

        Raises :class:`sheardiff.errors.StoreError` naming the path when it cannot be created
        (a file in its place, no permission, read-only file system).
        """
        try:
            for d in (self.runs_dir, self.failed_dir, self.claims_dir):
                d.mkdir(parents=True, exist_ok=True)
            marker = self.path / MARKER_FILE
            if not marker.exists():
                atomic_write_bytes(marker, json.dumps({"layout_version": LAYOUT_VERSION,
                                                       "created_by": f"sheardiff {code_version()}"}).encode())
        except (FileExistsError, NotADirectoryError):
            blocker = next((p for p in [self.path, *self.path.parents] if p.exists() and not p.is_dir()), self.path)
            raise StoreError(f"store {self.path}: cannot create the store directory: {blocker} is a file, "
                             "not a directory") from None
        except OSError as exc:
            raise StoreError(f"store {self.path}: cannot create the store: {exc.strerror or exc}"
                             f"{f' ({exc.filename})' if exc.filename else ''}") from None
        return self

    def ensure_writable(self) -> "Store":
        """:meth:`create`, then prove that every directory takes a file (write, fsync, delete).

        Raises :class:`sheardiff.errors.StoreError` naming the directory that refuses writes
        (permissions alone are not trusted: root ignores them, read-only mounts do not).
        """
        self.create()
        for d in (self.path, self.runs_dir, self.failed_dir, self.claims_dir):
            try:  # a unique temporary: concurrent sweeps probe the same store
                probe = _temp_path(d / "write-probe")
                try:
                    probe.write_bytes(b"probe")
                    with builtins.open(probe, "rb") as fh:
                        os.fsync(fh.fileno())
                finally:
                    probe.unlink(missing_ok=True)
            except OSError as exc:
                raise StoreError(f"store {self.path}: directory {d} is not writable: {exc.strerror or exc}") from None
        return self

    def run_path(self, key: str) -> Path:
        return self.runs_dir / f"{key}.nc"

    def checksum_path(self, key: str) -> Path:
        return self.runs_dir / f"{key}{CHECKSUM_SUFFIX}"

    def failure_path(self, key: str) -> Path:
        return self.failed_dir / f"{key}.json"

    def claim_path(self, key: str) -> Path:
        return self.claims_dir / f"{key}.json"

    def _rel(self, path: Path) -> str:
        try:
            return str(Path(path).relative_to(self.path))
        except ValueError:
            return str(path)

    # -- state of a run
    def is_complete(self, key: str, verify: bool = True) -> bool:
        """True if ``key`` has a run file (``verify``: that passes its checksum check).

        A run file that fails the check is quarantined (with a :class:`CorruptRunWarning`) and
        ``key`` counts as not complete, so a sweep runs it again.
        """
        path = self.run_path(key)
        if not path.is_file():
            return False
        if not verify:
            return True
        return self._check_or_quarantine(path) is None

    def status(self, key: str) -> str | None:
        """``"complete"``, ``"failed"`` or ``None`` (never attempted / lost in flight / quarantined)."""
        if self.is_complete(key):
            return STATUS_COMPLETE
        if self.failure_path(key).is_file():
            return STATUS_FAILED
        return None

    def complete_keys(self) -> set[str]:
        """Keys that have a run file (not verified; see :meth:`verify`)."""
        if not self.runs_dir.is_dir():
            return set()
        return {p.stem for p in self.runs_dir.glob("*.nc") if not p.name.startswith(".")}

    def failed_keys(self) -> set[str]:
        if not self.failed_dir.is_dir():
            return set()
        return {p.stem for p in self.failed_dir.glob("*.json") if not p.name.startswith(".")} - self.complete_keys()

    # -- writing
    def write_result(self, key: str, inputs: dict, result) -> Path:
        """Store one complete run atomically, with its checksum; removes an earlier failure record.

        ``result`` is a :class:`sheardiff.result.Result` (anything with ``to_xarray()``) or
        an ``xarray.Dataset`` in the ``Result.to_xarray`` layout (``attrs["summary_json"]``).
        Order: old checksum removed, run file renamed into place, new checksum renamed into
        place, so a crash never leaves a run file next to a checksum of other bytes.
        """
        self.create()
        ds = result.to_xarray() if hasattr(result, "to_xarray") else result
        ds = ds.copy()
        if "summary_json" not in ds.attrs:
            raise ValueError("dataset lacks attrs['summary_json'] (Result.to_xarray layout)")
        ds.attrs["store_key"] = key
        ds.attrs["store_code_version"] = code_version()
        ds.attrs["store_inputs_json"] = json.dumps(_jsonable(inputs))
        final = self.run_path(key)
        digest: list[str] = []

        def write_and_hash(tmp):
            _to_netcdf(ds, tmp)
            digest.append(sha256_file(tmp))

        self.checksum_path(key).unlink(missing_ok=True)
        atomic_write(final, write_and_hash)
        atomic_write_bytes(self.checksum_path(key), _checksum_line(digest[0], final.name))
        self.failure_path(key).unlink(missing_ok=True)
        return final

    def write_failure(self, key: str, inputs: dict, error: str) -> Path:
        """Record one failed run atomically (small JSON with the error text)."""
        self.create()
        record = {"key": key, "status": STATUS_FAILED, "inputs": _jsonable(inputs), "error": str(error),
                  "code_version": code_version(), "failed_at": _utc_now()}
        final = self.failure_path(key)
        atomic_write_bytes(final, json.dumps(record, indent=1).encode())
        return final

    def remove_stale_temporaries(self, older_than_s: float = 3600.0) -> int:
        """Delete temporaries left by killed writers (older than ``older_than_s``). [s]"""
        n = 0
        now = time.time()
        for d in (self.path, self.runs_dir, self.failed_dir, self.quarantine_dir):
            if not d.is_dir():
                continue
            for p in d.glob(".*.tmp-*"):
                try:
                    if now - p.stat().st_mtime > older_than_s:
                        p.unlink()
                        n += 1
                except FileNotFoundError:
                    pass
        return n

    # -- verification
    def _read_run_file(self, path: Path) -> dict:
        """Open a run file, read every variable, check its store attributes; returns its attrs.

        Raises (anything) when the file is not a complete run of this store.
        """
        attrs = dict(_read_netcdf(path).attrs)  # every variable read: a damaged file raises here
        summary = json.loads(attrs["summary_json"])
        if not isinstance(summary, dict):
            raise ValueError("attrs['summary_json'] is not a JSON object")
        stored_key = attrs.get("store_key")
        if stored_key is not None and stored_key != path.stem:
            raise ValueError(f"store_key {stored_key!r} does not match the file name")
        return attrs

    def _check_run_file(self, path: Path, deep: bool = False):
        """``(problem or None, stat, digest, adopt)`` of one run file.

        With a checksum the bytes are compared (once more on a mismatch, in case a writer
        replaced the file meanwhile); ``deep`` also opens and reads it. Without a checksum the
        file is always read in full; ``adopt`` then says its checksum may be written.
        """
        for attempt in (0, 1):
            sidecar = path.with_suffix(CHECKSUM_SUFFIX)
            try:
                st = path.stat()
            except FileNotFoundError:
                return None, None, None, False  # gone meanwhile (quarantined or replaced by someone else)
            try:
                expected = _parse_checksum(sidecar.read_text()) if sidecar.is_file() else None
            except (OSError, ValueError, UnicodeDecodeError) as exc:
                return f"unreadable checksum file {sidecar.name}: {exc}", st, None, False
            try:
                digest = sha256_file(path)
            except OSError as exc:
                return f"unreadable: {exc.strerror or exc}", st, None, False
            if expected is not None and digest != expected:
                if attempt == 0:
                    continue
                what = "empty file" if st.st_size == 0 else f"{st.st_size} bytes"
                return (f"checksum mismatch ({what}; sha256 {digest[:12]}..., expected {expected[:12]}...)",
                        st, digest, False)
            if expected is None or deep:
                try:
                    self._read_run_file(path)
                except Exception as exc:
                    what = "empty file" if st.st_size == 0 else f"{st.st_size} bytes"
                    return f"cannot be read as a run file ({what}): {type(exc).__name__}: {exc}", st, digest, False
            return None, st, digest, expected is None
        raise AssertionError("unreachable")  # pragma: no cover

    def _adopt(self, path: Path, st: os.stat_result, digest: str) -> bool:
        """Write the checksum of a run file that lacked one (if unchanged since it was read)."""
        try:
            if not _same_file(st, path.stat()):
                return False
            atomic_write_bytes(path.with_suffix(CHECKSUM_SUFFIX), _checksum_line(digest, path.name))
            return True
        except OSError:  # read-only store: it stays unverified, which is not an error
            return False

    def quarantine(self, path, reason: str, st: os.stat_result | None = None) -> Path | None:
        """Move ``path`` (and a run file's checksum) to ``quarantine/`` with a ``.why.json`` note.

        Warns with :class:`CorruptRunWarning` naming the file and the reason. ``st``: the stat
        the reason refers to; a file changed since (a writer replaced it) is left alone. Returns
        the new path, or ``None`` if the file could not be moved (it is then only reported).
        """
        path = Path(path)
        rel = self._rel(path)
        try:
            if st is not None and not _same_file(st, path.stat()):
                return None
            self.quarantine_dir.mkdir(parents=True, exist_ok=True)
            stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
            dest = self.quarantine_dir / f"{path.stem}.{stamp}-{os.getpid()}{path.suffix}"
            note = {"file": rel, "reason": reason, "quarantined_at": _utc_now(), "host": socket.gethostname(),
                    "pid": os.getpid()}
            atomic_write_bytes(dest.with_name(dest.name + ".why.json"), json.dumps(note, indent=1).encode())
            os.replace(path, dest)  # the run file first: a crash after it leaves only a stray checksum
            sidecar = path.with_suffix(CHECKSUM_SUFFIX)
            if path.suffix == ".nc" and sidecar.is_file():
                os.replace(sidecar, dest.with_suffix(CHECKSUM_SUFFIX))
            _fsync_dir(path.parent)
        except FileNotFoundError:
            return None  # someone else moved it first
        except OSError as exc:
            warnings.warn(f"store {self.path}: {rel}: {reason}; could not move it to quarantine/: "
                          f"{exc.strerror or exc}; it is ignored", CorruptRunWarning, stacklevel=3)
            return None
        warnings.warn(f"store {self.path}: {rel}: {reason}; moved to {self._rel(dest)}", CorruptRunWarning,
                      stacklevel=3)
        return dest

    def _check_or_quarantine(self, path: Path, deep: bool = False) -> str | None:
        problem, st, digest, adopt = self._check_run_file(path, deep=deep)
        if problem is not None:
            self.quarantine(path, problem, st)
        elif adopt:
            self._adopt(path, st, digest)
        return problem

    def _check_failure_record(self, path: Path) -> tuple[str | None, dict | None]:
        try:
            with builtins.open(path) as fh:
                record = json.load(fh)
            if not isinstance(record, dict) or not isinstance(record.get("inputs"), dict):
                raise ValueError("no 'inputs' object")
        except (OSError, ValueError, UnicodeDecodeError) as exc:
            return f"unreadable failure record: {type(exc).__name__}: {exc}", None
        if not has_parameters(record["inputs"]):
            return "failure record without parameters (phi and St or tau_p)", None
        return None, record

    def verify(self, repair: bool = False) -> VerifyReport:
        """Check every file of the store: each run file's checksum and full readability, each
        failure record's JSON, stray checksums.

        ``repair``: move every bad file to ``quarantine/`` (so a sweep re-runs its point) and
        write the checksum of complete run files that lack one. Without it nothing is changed.
        """
        report = VerifyReport()
        runs = sorted(p for p in self.runs_dir.glob("*.nc") if not p.name.startswith(".")) \
            if self.runs_dir.is_dir() else []
        for path in runs:
            report.n_runs += 1
            problem, st, digest, adopt = self._check_run_file(path, deep=True)
            if problem is not None:
                pr = Problem("corrupt run", self._rel(path), problem)
                if repair:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", CorruptRunWarning)
                        dest = self.quarantine(path, problem, st)
                    pr.action = f"moved to {self._rel(dest)}" if dest is not None else "could not be moved"
                report.problems.append(pr)
            elif adopt:
                report.n_adopted += 1
                if repair:
                    self._adopt(path, st, digest)
        run_stems = {p.stem for p in runs}
        for sidecar in sorted(self.runs_dir.glob(f"*{CHECKSUM_SUFFIX}")) if self.runs_dir.is_dir() else []:
            if sidecar.stem not in run_stems and not sidecar.name.startswith("."):
                pr = Problem("orphan checksum", self._rel(sidecar), "checksum without its run file")
                if repair:
                    sidecar.unlink(missing_ok=True)
                    pr.action = "deleted"
                report.problems.append(pr)
        fails = sorted(p for p in self.failed_dir.glob("*.json") if not p.name.startswith(".")) \
            if self.failed_dir.is_dir() else []
        for path in fails:
            report.n_failures += 1
            problem, _ = self._check_failure_record(path)
            if problem is not None:
                pr = Problem("bad failure record", self._rel(path), problem)
                if repair:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", CorruptRunWarning)
                        dest = self.quarantine(path, problem)
                    pr.action = f"moved to {self._rel(dest)}" if dest is not None else "could not be moved"
                report.problems.append(pr)
        return report

    # -- reading
    def load(self, key: str):
        """The stored ``xarray.Dataset`` of a complete run (loaded into memory, file closed).

        Raises ``FileNotFoundError`` if ``key`` has no run file and :class:`CorruptRunError`
        if its file fails verification (the file is then quarantined).
        """

        path = self.run_path(key)
        if not path.is_file():
            raise FileNotFoundError(f"store {self.path}: no run file for key {key}")
        problem = self._check_or_quarantine(path)
        if problem is None:
            try:
                return _read_netcdf(path)
            except FileNotFoundError:
                raise
            except Exception as exc:
                problem = f"cannot be read as a run file: {type(exc).__name__}: {exc}"
                self.quarantine(path, problem)
        raise CorruptRunError(f"store {self.path}: run file {self._rel(path)} is corrupt ({problem}); "
                              "it was moved to quarantine/ and its point will be re-run by the next sweep")

    def load_result(self, key: str):
        """The stored run as a :class:`sheardiff.result.Result` (via ``Result.from_xarray``)."""
        from sheardiff.result import Result

        return Result.from_xarray(self.load(key))

    def failure(self, key: str) -> dict:
        with builtins.open(self.failure_path(key)) as fh:
            return json.load(fh)

    def _row_from_run(self, path: Path, attrs: dict | None = None) -> dict:

        if attrs is None:
            attrs = _read_netcdf(path, attrs_only=True)
        from sheardiff.result import _green_kubo_layout, from_json

        summary = _green_kubo_layout(from_json(attrs["summary_json"]))
        row = flatten_summary(summary)
        stored_inputs = json.loads(attrs.get("store_inputs_json", "{}"))
        for k, v in stored_inputs.items():
            row.setdefault(k, v)
        row["key"] = attrs.get("store_key", path.stem)
        row["status"] = STATUS_COMPLETE
        row["error"] = ""
        row["code_version"] = attrs.get("store_code_version", "")
        row["file"] = str(path.relative_to(self.path))
        return row

    def _row_from_failure(self, path: Path, record: dict) -> dict:
        row = dict(record.get("inputs", {}))
        row["key"] = record.get("key", path.stem)
        row["status"] = STATUS_FAILED
        row["error"] = record.get("error", "")
        row["code_version"] = record.get("code_version", "")
        row["file"] = str(path.relative_to(self.path))
        return row

    def _fingerprint(self) -> tuple[str, list[Path], list[Path]]:
        runs = sorted(p for p in self.runs_dir.glob("*.nc") if not p.name.startswith(".")) \
            if self.runs_dir.is_dir() else []
        complete = {p.stem for p in runs}
        fails = sorted(p for p in self.failed_dir.glob("*.json")
                       if not p.name.startswith(".") and p.stem not in complete) \
            if self.failed_dir.is_dir() else []
        h = hashlib.sha256()
        for p in runs + fails + [p.with_suffix(CHECKSUM_SUFFIX) for p in runs]:
            try:
                st = p.stat()
                h.update(f"{p.relative_to(self.path)}|{st.st_size}|{st.st_mtime_ns}\n".encode())
            except FileNotFoundError:
                h.update(f"{p.relative_to(self.path)}|-\n".encode())
        return h.hexdigest(), runs, fails

    def catalog(self, use_cache: bool = True) -> pd.DataFrame:
        """One row per run (complete and failed), built from the verified run files.

        A run file that fails its checksum or cannot be read, and a failure record that
        cannot be read or names no parameters, is quarantined with a
        :class:`CorruptRunWarning` and has no row: every row has ``phi`` and ``St``/``tau_p``.
        The result is cached in ``catalog.csv`` with a fingerprint (name, size, mtime) of the
        run files and their checksums; the cache is used only while the fingerprint matches.
        """
        import pandas as pd

        fingerprint, runs, fails = self._fingerprint()
        if use_cache and self.catalog_path.is_file():
            cached = self._read_cache(fingerprint)
            if cached is not None:
                return cached
        rows, changed = [], False
        for p in runs:
            problem, st, digest, adopt = self._check_run_file(p)
            if problem is None and st is None:
                changed = True  # vanished meanwhile
                continue
            row = None
            if problem is None:
                try:
                    row = self._row_from_run(p)
                    if not has_parameters(row):
                        problem = "run file without parameters (phi and St or tau_p)"
                except Exception as exc:
                    problem = f"cannot be read as a run file: {type(exc).__name__}: {exc}"
            if problem is not None:
                self.quarantine(p, problem, st)
                changed = True
                continue
            if adopt:
                changed |= self._adopt(p, st, digest)
            rows.append(row)
        for p in fails:
            problem, record = self._check_failure_record(p)
            if problem is not None:
                self.quarantine(p, problem)
                changed = True
                continue
            rows.append(self._row_from_failure(p, record))
        df = pd.DataFrame(rows)
        if df.empty:
            df = pd.DataFrame(columns=list(LEADING_COLUMNS) + ["error", "code_version", "file"])
        lead = [c for c in LEADING_COLUMNS if c in df.columns]
        df = df[lead + [c for c in df.columns if c not in lead]]
        df = df.sort_values([c for c in ("St", "phi", "seed", "key") if c in df.columns],
                            kind="stable").reset_index(drop=True)
        if use_cache and self.path.is_dir() and not changed:  # after a change: rebuilt next time
            try:
                self._write_cache(df, fingerprint)
            except OSError:  # read-only store: the cache is optional
                pass
        return df

    def _read_cache(self, fingerprint: str) -> pd.DataFrame | None:
        import pandas as pd

        try:
            with builtins.open(self.catalog_path) as fh:
                first = fh.readline().rstrip("\n")
                if first != _FINGERPRINT_PREFIX + fingerprint:
                    return None
                df = pd.read_csv(fh, keep_default_na=False, na_values=["", "nan", "NaN"])
        except Exception:
            return None
        if "error" in df.columns:
            err = df["error"].astype(object)
            df["error"] = err.where(err.notna(), "").astype(str)
        return df

    def _write_cache(self, df: pd.DataFrame, fingerprint: str) -> None:
        text = _FINGERPRINT_PREFIX + fingerprint + "\n" + df.to_csv(index=False)
        atomic_write_bytes(self.catalog_path, text.encode())


def open(path, use_cache: bool = True) -> pd.DataFrame:  # noqa: A001 - the documented API name
    """The catalog of the store at ``path`` as one DataFrame, one row per run.

    Columns: ``key``, ``status`` (``complete`` or ``failed``), every input (``St``, ``phi``,
    ``e``, ``L``, ``seed``, ...), the flattened scalar results (``T``, ``T_ij_22``, ``D_22``,
    ``D_err_22``, ``tau_c``, ...), ``error`` (text, empty when complete), ``code_version``
    and ``file`` (relative to the store).
    """
    return Store(path).catalog(use_cache=use_cache)


def format_exception(exc: BaseException) -> str:
    """Error text stored for a failed run: type, message and traceback."""
    return "".join(_traceback.format_exception(type(exc), exc, exc.__traceback__))


__all__ = ["Store", "open", "run_key", "normalise_inputs", "flatten_summary", "code_version", "sha256_file",
           "has_parameters", "atomic_write_bytes", "atomic_write_netcdf", "Problem", "VerifyReport",
           "CorruptRunWarning", "CorruptRunError", "STATUS_COMPLETE", "STATUS_FAILED"]
