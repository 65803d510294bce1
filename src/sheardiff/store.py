"""Embedded results store: one self-describing netCDF file per run, a catalog DataFrame.

Layout of a store directory (no server, no database)::

    <store>/
      STORE.json            marker: layout version
      runs/<key>.nc         one complete run: ``Result.to_xarray()`` (inputs, outputs, MSD
                            curves) plus the store attributes ``store_key``,
                            ``store_code_version``, ``store_inputs_json``
      failed/<key>.json     one failed run: inputs, code version, error text
      catalog.csv           a cache of :func:`open`, rebuilt from runs/ and failed/ whenever
                            they change; deleting it loses nothing

The run files are the source of truth. Every file is written atomically: a temporary file
in the same directory, flushed and ``fsync``-ed, then ``os.replace``-d onto its final name,
then the directory is ``fsync``-ed. A process killed at any moment (``kill -9`` included)
leaves either the complete old state or the complete new one; half-written temporaries
(``.*.tmp-*``) are never read and are swept by :meth:`Store.remove_stale_temporaries`.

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
import tempfile
import time
import traceback as _traceback
from pathlib import Path

import numpy as np
import pandas as pd

#: Version of the on-disk layout (bump when the layout changes). [-]
LAYOUT_VERSION = 1
RUNS_DIR = "runs"
FAILED_DIR = "failed"
CATALOG_FILE = "catalog.csv"
MARKER_FILE = "STORE.json"
STATUS_COMPLETE = "complete"
STATUS_FAILED = "failed"
_FINGERPRINT_PREFIX = "# fingerprint="

#: Summary entries that are 3x3 tensors, flattened as ``name_ij`` (i, j = 1, 2, 3).
TENSOR_KEYS = ("T_ij", "T_ij_err", "collisional_stress", "D", "D_err", "D_green_kubo")
#: Columns that lead the catalog, in this order.
LEADING_COLUMNS = ("key", "status", "St", "phi", "e", "L", "seed", "collisions_per_particle")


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


def atomic_write_netcdf(final: Path, dataset) -> None:
    """``dataset.to_netcdf`` (netCDF4 format) onto ``final`` atomically."""
    atomic_write(final, lambda tmp: dataset.to_netcdf(tmp, engine="netcdf4"))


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
        self.catalog_path = self.path / CATALOG_FILE

    # -- layout
    def create(self) -> "Store":
        """Create the directory layout (idempotent)."""
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        self.failed_dir.mkdir(parents=True, exist_ok=True)
        marker = self.path / MARKER_FILE
        if not marker.exists():
            atomic_write_bytes(marker, json.dumps({"layout_version": LAYOUT_VERSION,
                                                   "created_by": f"sheardiff {code_version()}"}).encode())
        return self

    def run_path(self, key: str) -> Path:
        return self.runs_dir / f"{key}.nc"

    def failure_path(self, key: str) -> Path:
        return self.failed_dir / f"{key}.json"

    # -- state of a run
    def is_complete(self, key: str) -> bool:
        """True if the run file of ``key`` exists (it is only ever created complete)."""
        return self.run_path(key).is_file()

    def status(self, key: str) -> str | None:
        """``"complete"``, ``"failed"`` or ``None`` (never attempted / lost in flight)."""
        if self.is_complete(key):
            return STATUS_COMPLETE
        if self.failure_path(key).is_file():
            return STATUS_FAILED
        return None

    def complete_keys(self) -> set[str]:
        if not self.runs_dir.is_dir():
            return set()
        return {p.stem for p in self.runs_dir.glob("*.nc") if not p.name.startswith(".")}

    def failed_keys(self) -> set[str]:
        if not self.failed_dir.is_dir():
            return set()
        return {p.stem for p in self.failed_dir.glob("*.json") if not p.name.startswith(".")} - self.complete_keys()

    # -- writing
    def write_result(self, key: str, inputs: dict, result) -> Path:
        """Store one complete run atomically; removes an earlier failure record of ``key``.

        ``result`` is a :class:`sheardiff.result.Result` (anything with ``to_xarray()``) or
        an ``xarray.Dataset`` in the ``Result.to_xarray`` layout (``attrs["summary_json"]``).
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
        atomic_write_netcdf(final, ds)
        self.failure_path(key).unlink(missing_ok=True)
        return final

    def write_failure(self, key: str, inputs: dict, error: str) -> Path:
        """Record one failed run atomically (small JSON with the error text)."""
        self.create()
        record = {"key": key, "status": STATUS_FAILED, "inputs": _jsonable(inputs), "error": str(error),
                  "code_version": code_version(), "failed_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        final = self.failure_path(key)
        atomic_write_bytes(final, json.dumps(record, indent=1).encode())
        return final

    def remove_stale_temporaries(self, older_than_s: float = 3600.0) -> int:
        """Delete temporaries left by killed writers (older than ``older_than_s``). [s]"""
        n = 0
        now = time.time()
        for d in (self.path, self.runs_dir, self.failed_dir):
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

    # -- reading
    def load(self, key: str):
        """The stored ``xarray.Dataset`` of a complete run (loaded into memory, file closed)."""
        import xarray as xr

        with xr.open_dataset(self.run_path(key)) as ds:
            return ds.load()

    def load_result(self, key: str):
        """The stored run as a :class:`sheardiff.result.Result` (via ``Result.from_xarray``)."""
        from sheardiff.result import Result

        return Result.from_xarray(self.load(key))

    def failure(self, key: str) -> dict:
        with builtins.open(self.failure_path(key)) as fh:
            return json.load(fh)

    def _row_from_run(self, path: Path) -> dict:
        import xarray as xr

        with xr.open_dataset(path) as ds:
            attrs = dict(ds.attrs)
        from sheardiff.result import from_json

        summary = from_json(attrs["summary_json"])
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

    def _row_from_failure(self, path: Path) -> dict:
        with builtins.open(path) as fh:
            record = json.load(fh)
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
        for p in runs + fails:
            st = p.stat()
            h.update(f"{p.relative_to(self.path)}|{st.st_size}|{st.st_mtime_ns}\n".encode())
        return h.hexdigest(), runs, fails

    def catalog(self, use_cache: bool = True) -> pd.DataFrame:
        """One row per run (complete and failed), built from the run files.

        The result is cached in ``catalog.csv`` with a fingerprint of the run files; the cache
        is used only while the fingerprint matches, so it can never be stale.
        """
        fingerprint, runs, fails = self._fingerprint()
        if use_cache and self.catalog_path.is_file():
            cached = self._read_cache(fingerprint)
            if cached is not None:
                return cached
        rows = []
        for p in runs:
            try:
                rows.append(self._row_from_run(p))
            except Exception as exc:  # unreadable file: report it, never hide it
                rows.append({"key": p.stem, "status": STATUS_FAILED, "file": str(p.relative_to(self.path)),
                             "error": f"unreadable run file: {exc!r}"})
        for p in fails:
            try:
                rows.append(self._row_from_failure(p))
            except Exception as exc:
                rows.append({"key": p.stem, "status": STATUS_FAILED, "file": str(p.relative_to(self.path)),
                             "error": f"unreadable failure record: {exc!r}"})
        df = pd.DataFrame(rows)
        if df.empty:
            df = pd.DataFrame(columns=list(LEADING_COLUMNS) + ["error", "code_version", "file"])
        lead = [c for c in LEADING_COLUMNS if c in df.columns]
        df = df[lead + [c for c in df.columns if c not in lead]]
        df = df.sort_values([c for c in ("St", "phi", "seed", "key") if c in df.columns],
                            kind="stable").reset_index(drop=True)
        if use_cache and self.path.is_dir():
            try:
                self._write_cache(df, fingerprint)
            except OSError:  # read-only store: the cache is optional
                pass
        return df

    def _read_cache(self, fingerprint: str) -> pd.DataFrame | None:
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


__all__ = ["Store", "open", "run_key", "normalise_inputs", "flatten_summary", "code_version",
           "atomic_write_bytes", "atomic_write_netcdf", "STATUS_COMPLETE", "STATUS_FAILED"]
