"""Crash-safe storage: atomic file writes and a resumable chunked zarr store.

Two building blocks, independent of what is stored:

* ``atomic_write_bytes / atomic_write_text / atomic_write_json`` and the ``atomic_path`` context
  manager (for writers that want a file name, e.g. ``savefig``): the data go to a temporary file
  in the target's directory, are flushed and fsync'ed, and ``os.replace`` puts them in place.
  A reader sees either the old file or the complete new one, never a torn one.
  ``atomic_dir`` does the same for a directory tree; ``write_zarr`` writes a Dataset through it,
  ``write_netcdf`` a Dataset to one netCDF file through ``atomic_path``.
* ``ChunkStore``: a zarr group plus ``manifest.json``.  The manifest records the settings and
  their content hash (``settings_hash``) and the keys of completed *pieces* with small metadata
  (e.g. the state a parameter sweep continues from).  A piece is written region by region into
  zarr arrays whose chunk boundaries it must respect (one piece never shares a zarr chunk with
  another), and only then marked complete by an atomic rewrite of the manifest.  A process killed
  at any moment leaves every piece either complete-and-marked or unmarked; unmarked pieces are
  recomputed and overwritten on restart.  Opening a store with different settings is refused
  (or, with ``overwrite=True``, starts afresh).  The manifest also records the size and SHA-256
  of every chunk file a piece wrote (the chunks written since the previous ``mark_done``; a
  chunk of fill values only, which zarr does not store, is recorded as absent), and reopening a
  store verifies every completed piece against them: a piece with a changed, truncated, missing
  or unexpected chunk file, or recorded without hashes, is named in ``ChunkStore.corrupt``, its
  files are removed and it is recomputed like an unfinished one.

``directory_lock`` holds the exclusive lock of a directory a process writes into.

``sha256_file``, ``file_record`` and ``check_record`` record the size and SHA-256 of a file, or
of every file of a directory tree (a zarr store), and check a path against such a record,
naming the first file that differs (the study runner verifies stored parts with them).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import shutil
import tempfile
import uuid
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

MANIFEST = "manifest.json"
FORMAT = "geardyn-chunkstore-1"


# -- atomic writes ------------------------------------------------------------------------------
def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _file_mode(path: Path) -> int:
    """The mode a plain ``open(path, "w")`` would give (keep an existing file's mode)."""
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


#: the lock file of a directory a geardyn process writes into (study runs, CLI --out)
LOCK_NAME = ".geardyn.lock"


@contextlib.contextmanager
def directory_lock(path, message: str | None = None, error=ValueError) -> Iterator[Path]:
    """Hold an exclusive ``flock`` on ``path/.geardyn.lock`` for the ``with`` block (released by
    the OS when the process dies).  If another process holds it, raise ``error(message)``
    (default: a message naming the directory and the lock file)."""
    import fcntl

    lock = Path(path) / LOCK_NAME
    fh = open(lock, "a+b")  # noqa: SIM115 - held for the whole block
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise error(message or f"another geardyn process is writing into {path} (it holds "
                                   f"the lock {lock}); wait for it or choose another "
                                   f"directory") from None
        yield lock
    finally:
        fh.close()


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path`` atomically.

    The temporary name keeps the target's suffix (writers such as ``savefig`` choose the format
    from it).  On an exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sfx = path.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{sfx}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        os.chmod(tmp, _file_mode(path))
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, ``os.replace``)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path, text: str, encoding: str = "utf-8") -> Path:
    return atomic_write_bytes(path, text.encode(encoding))


def atomic_write_json(path, obj, **kw) -> Path:
    """``json.dumps(canonical(obj))`` written atomically (floats round-trip exactly)."""
    kw.setdefault("indent", 1)
    kw.setdefault("sort_keys", True)
    return atomic_write_text(path, json.dumps(canonical(obj), **kw) + "\n")


@contextlib.contextmanager
def atomic_dir(path) -> Iterator[Path]:
    """Yield a temporary directory next to ``path`` that replaces ``path`` on success.

    An existing ``path`` is first renamed aside, then the new tree is renamed in, then the old
    one is deleted; a crash leaves either the old or the new tree under ``path`` (plus, at
    worst, a hidden leftover that the next call ignores)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmpdir", dir=path.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if path.exists():
        old = path.parent / f".{path.name}.{uuid.uuid4().hex}.old"
        os.replace(path, old)
    os.replace(tmp, path)
    _fsync_dir(path.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def save_dataset(ds, path, what: str) -> str:
    """Write ``ds`` to ``path``: a ``.zarr`` directory (``write_zarr``, atomic) or a ``.nc`` file
    (h5netcdf; complex and bool columns need its ``invalid_netcdf`` mode).  ``what`` names the
    object in errors ("branch", "curve")."""
    path = os.fspath(path)
    if path.endswith(".nc"):
        try:
            ds.to_netcdf(path, engine="h5netcdf", invalid_netcdf=True)
        except ImportError as exc:
            raise ImportError(f"saving {path!r} as netCDF needs h5py for the h5netcdf "
                              f"engine ({exc}); save to a '.zarr' path instead") from exc
    elif path.endswith(".zarr"):
        write_zarr(ds, path)
    else:
        raise ValueError(f"{what} file {path!r} must end with '.zarr' or '.nc'")
    return path


def load_dataset(path, what: str):
    """Read a Dataset written by ``save_dataset`` (fully loaded into memory)."""
    import xarray as xr

    path = os.fspath(path)
    if path.endswith(".nc"):
        return xr.open_dataset(path, engine="h5netcdf").load()
    if path.endswith(".zarr"):
        return xr.open_zarr(path, consolidated=False).load()
    raise ValueError(f"{what} file {path!r} must end with '.zarr' or '.nc'")


def netcdf_engine() -> str:
    """``"h5netcdf"`` (netCDF-4) when h5py is importable, else ``"scipy"`` (netCDF-3)."""
    try:
        import h5py  # noqa: F401

        return "h5netcdf"
    except ImportError:
        return "scipy"


def write_netcdf(ds, path) -> Path:
    """Write the Dataset ``ds`` to the netCDF file ``path`` atomically (``atomic_path``) with
    ``netcdf_engine()``; returns ``path``."""
    path = Path(path)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine=netcdf_engine())
    return path


def write_zarr(ds, path) -> Path:
    """Write the xarray Dataset ``ds`` to the zarr store ``path`` (replacing it), atomically.

    Fixed-width unicode variables are stored as variable-length strings (the string type of
    the Zarr v3 specification).  The metadata is consolidated into the root ``zarr.json``
    (zarr-python's extension of v3, which it warns about) so that ``xarray.open_zarr(path)``
    opens the store without a warning.
    """
    import warnings

    strings = {name: ds[name].astype(object) for name in ds.variables
               if ds[name].dtype.kind == "U"}
    with atomic_dir(path) as tmp, warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Consolidated metadata is currently not part")
        ds.assign(strings).to_zarr(tmp, mode="w", consolidated=True)
    return Path(path)


# -- content hashing ----------------------------------------------------------------------------
def sha256_file(path) -> str:
    """SHA-256 (hex) of the bytes of the file ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_record(path) -> dict:
    """``{"bytes", "sha256"}`` of a file, or for a directory (a zarr store)
    ``{"directory": True, "files": {relative path: {"bytes", "sha256"}}}`` of every file in
    its tree (relative paths with ``/``, sorted)."""
    path = Path(path)
    if path.is_dir():
        files = {}
        for p in sorted(path.rglob("*")):
            if p.is_file():
                files[p.relative_to(path).as_posix()] = file_record(p)
        return {"directory": True, "files": files}
    return {"bytes": path.stat().st_size, "sha256": sha256_file(path)}


def check_record(path, record: dict, name: str | None = None) -> str | None:
    """``None`` when ``path`` matches ``record`` (from ``file_record``); otherwise a sentence
    that names the first file that differs (``name`` is how ``path`` is shown) and how."""
    path = Path(path)
    name = str(path) if name is None else name
    if record.get("directory"):
        if not path.is_dir():
            return f"{name} is missing (a directory was recorded)"
        files = record.get("files")
        if not isinstance(files, dict):
            return f"{name} was recorded without file hashes, so it cannot be verified"
        present = {p.relative_to(path).as_posix() for p in path.rglob("*") if p.is_file()}
        for rel in sorted(present | set(files)):
            if rel not in files:
                return f"{name}/{rel} is not one of the recorded files"
            bad = check_record(path / rel, files[rel], f"{name}/{rel}")
            if bad is not None:
                return bad
        return None
    if not path.is_file():
        return f"{name} is missing"
    size = path.stat().st_size
    if "bytes" in record and size != record["bytes"]:
        return f"{name} has {size} bytes, {record['bytes']} were recorded (truncated or changed)"
    if "sha256" not in record:
        return f"{name} was recorded without a hash, so it cannot be verified"
    if sha256_file(path) != record["sha256"]:
        return f"{name} does not match its recorded SHA-256 (changed since it was written)"
    return None


def canonical(obj):
    """A JSON-serialisable, order-stable form of ``obj`` (dataclasses, numpy, tuples, sets).

    Non-finite floats become the strings ``"nan"``, ``"inf"``, ``"-inf"`` so that the JSON is
    standard; finite floats are kept as floats (``repr`` round-trips them exactly)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"__type__": type(obj).__name__,
                **{f.name: canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, Mapping):
        return {str(k): canonical(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": canonical(obj.tolist()), "dtype": str(obj.dtype),
                "shape": list(obj.shape)}
    if isinstance(obj, (list, tuple)):
        return [canonical(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return sorted(canonical(v) for v in obj)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        if math.isfinite(v):
            return v
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot hash settings value {obj!r} of type {type(obj).__name__}")


def settings_hash(settings) -> str:
    """SHA-256 of the canonical JSON of ``settings`` (hex)."""
    text = json.dumps(canonical(settings), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# -- the chunk store ----------------------------------------------------------------------------
class SettingsMismatch(ValueError):
    """The store at this path was created with other settings."""


class ChunkStore:
    """A resumable zarr group with a manifest of completed pieces (see the module docstring).

    Parameters
    ----------
    path : directory of the store (created if missing).
    settings : everything that determines the content (hashed; stored in the manifest).
    overwrite : start afresh when the existing store has other settings (else
        ``SettingsMismatch``).
    """

    def __init__(self, path, settings, *, overwrite: bool = False):
        import zarr

        self.path = Path(path)
        self.settings = canonical(settings)
        self.hash = settings_hash(settings)
        manifest = self._read_manifest()
        if manifest is not None and manifest.get("settings_hash") != self.hash:
            if not overwrite:
                raise SettingsMismatch(
                    f"the store {self.path} holds results for other settings (hash "
                    f"{manifest.get('settings_hash', '?')[:12]}, these are {self.hash[:12]}); "
                    f"use another path or overwrite=True")
            shutil.rmtree(self.path)
            manifest = None
        if manifest is None:
            if self.path.exists() and any(self.path.iterdir()):
                if not overwrite:
                    raise SettingsMismatch(f"{self.path} exists, is not empty and is not a "
                                           f"geardyn chunk store; use overwrite=True")
                shutil.rmtree(self.path)
            self.path.mkdir(parents=True, exist_ok=True)
            manifest = {"format": FORMAT, "settings_hash": self.hash,
                        "settings": self.settings, "pieces": {}}
            self.group = zarr.open_group(str(self.path), mode="a")
            self._manifest = manifest
            self._write_manifest()
        else:
            self._manifest = manifest
            self.group = zarr.open_group(str(self.path), mode="a")
        #: chunk files written since the last ``mark_done`` (they belong to the next piece)
        self._pending: set[str] = set()
        #: one sentence per completed piece that failed verification on opening (recomputed)
        self.corrupt: list[str] = self._verify_pieces()

    # verification ----------------------------------------------------------------------------
    def _verify_pieces(self) -> list[str]:
        """Check every completed piece's chunk files against their records; drop (and delete the
        files of) the pieces that fail, so that they are recomputed."""
        pieces = self._manifest["pieces"]
        records = self._manifest.setdefault("files", {})
        bad = []
        for key in sorted(pieces):
            rec = records.get(key)
            why = None
            if not isinstance(rec, dict):
                why = (f"piece {key!r} of {self.path} was recorded without file hashes, so it "
                       f"cannot be verified")
            else:
                for rel in sorted(rec):
                    f = self.path / rel
                    if rec[rel].get("absent"):
                        if f.exists():
                            why = (f"{f} exists although piece {key!r} left that chunk to the "
                                   f"fill value")
                    else:
                        why = check_record(f, rec[rel], str(f))
                    if why is not None:
                        break
            if why is None:
                continue
            bad.append(f"{why}; recomputing piece {key!r}")
            pieces.pop(key)
            for rel in (rec if isinstance(rec, dict) else {}):
                with contextlib.suppress(FileNotFoundError):
                    (self.path / rel).unlink()
            records.pop(key, None)
        if bad:
            self._write_manifest()
        return bad

    def _chunk_files(self, name: str, arr, region) -> list[str]:
        """Relative paths of the chunk files of ``arr`` (array ``name``) that ``region``
        touches."""
        import itertools

        if region is Ellipsis:
            region = ()
        region = tuple(region) if isinstance(region, tuple) else (region,)
        region = region + (slice(None),) * (len(arr.shape) - len(region))
        ranges = []
        for sl, n, c in zip(region, arr.shape, arr.chunks, strict=True):
            if isinstance(sl, slice):
                lo, hi, _ = sl.indices(n)
            else:
                lo = int(sl) % n if n else 0
                hi = lo + 1
            ranges.append(range(lo // c, (hi - 1) // c + 1) if hi > lo else range(0))
        enc = arr.metadata.chunk_key_encoding
        return [f"{name}/{enc.encode_chunk_key(idx)}" for idx in itertools.product(*ranges)]

    # manifest --------------------------------------------------------------------------------
    def _read_manifest(self):
        f = self.path / MANIFEST
        if not f.exists():
            return None
        with open(f, encoding="utf-8") as fh:
            return json.load(fh)

    def _write_manifest(self) -> None:
        atomic_write_json(self.path / MANIFEST, self._manifest)

    @property
    def completed(self) -> dict:
        """``{key: metadata}`` of the completed pieces."""
        return dict(self._manifest["pieces"])

    def is_done(self, key: str) -> bool:
        return key in self._manifest["pieces"]

    def meta(self, key: str):
        return self._manifest["pieces"][key]

    def mark_done(self, key: str, meta=None) -> None:
        """Record piece ``key`` as complete (call after all its data are written), with the
        size and SHA-256 of the chunk files written since the previous ``mark_done``."""
        files = {}
        for rel in sorted(self._pending):
            f = self.path / rel
            files[rel] = file_record(f) if f.is_file() else {"absent": True}
        self._manifest["pieces"][key] = canonical(meta if meta is not None else {})
        self._manifest.setdefault("files", {})[key] = files
        self._write_manifest()
        self._pending.clear()

    @property
    def attrs(self) -> dict:
        return self._manifest.setdefault("attrs", {})

    def set_attrs(self, **attrs) -> None:
        self._manifest.setdefault("attrs", {}).update(canonical(attrs))
        self._write_manifest()

    # arrays ----------------------------------------------------------------------------------
    def require_array(self, name: str, shape, chunks, dtype, fill_value=None, dims=None):
        """Create (or open, checking the layout) the zarr array ``name``."""
        shape = tuple(int(s) for s in shape)
        chunks = tuple(int(c) for c in chunks)
        arr = None
        if (self.path / name).exists():
            try:
                arr = self.group[name]
            except Exception as exc:  # torn metadata of a killed first run
                if self._manifest["pieces"]:
                    raise ValueError(f"array {name!r} in {self.path} is unreadable although "
                                     f"pieces are marked complete; use overwrite=True") from exc
                shutil.rmtree(self.path / name)
                arr = None
        if arr is not None:
            if tuple(arr.shape) != shape or tuple(arr.chunks) != chunks:
                raise ValueError(f"array {name!r} in {self.path} has shape {arr.shape} / chunks "
                                 f"{arr.chunks}, expected {shape} / {chunks}")
            return arr
        if fill_value is None:
            fill_value = np.nan if np.dtype(dtype).kind == "f" else 0
        kw = {}
        if dims is not None:
            kw["attributes"] = {"_ARRAY_DIMENSIONS": list(dims)}
        return self.group.create_array(name, shape=shape, chunks=chunks, dtype=dtype,
                                       fill_value=fill_value, **kw)

    def write(self, name: str, region, data) -> None:
        """Write ``data`` into ``region`` (a tuple of slices) of array ``name``."""
        arr = self.group[name]
        arr[region] = data
        self._pending.update(self._chunk_files(name, arr, region))

    def read(self, name: str, region=Ellipsis) -> np.ndarray:
        return np.asarray(self.group[name][region])
