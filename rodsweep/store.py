"""Results files (HDF5): the only module that touches h5py. One writer, the parent process.

Layout (schema ``rodsweep-results/1``; one study configuration per file)::

    /                     attrs: schema, rodsweep_version, git_commit ("" = unknown), git_dirty
                                 (-1 unknown, 0 clean, 1 dirty), created_utc, hostname, argv,
                                 python_version, numpy_version, numba_version, h5py_version,
                                 hdf5_version
    /provenance/config_yaml            vlen utf-8 scalar: the exact study-file text
    /provenance/config_resolved_json   vlen utf-8 scalar: Study.resolved() as JSON
                attrs: config_sha256 (of config_yaml), source
    /<study>/             attrs: study, columns (JSON list, table order), n_points, n_done,
                                 n_failed, started_utc, finished_utc, wall_s, warm_up_s, n_resumes;
                                 written by the sweep: points_wall_s (the points alone, after
                                 start-up and warm-up), backend_used, warm_up_*, worker_*
        run               int64 (n_points,) dimension scale 0..n-1
        <column>          (n_points,) f8 (NaN fill) | i8 (-1 fill) | vlen str ("" fill),
                          attrs units, long_name; dimension 0 attached to ``run``
        arrays/<run_id>/<name>   per-point arrays returned by run_point in ``_arrays``
    /simulate/t, E_B, ... a one-point ``simulate`` study also writes its arrays here
                          (``write_trajectory``), with dimension scales ``t`` and ``<name>_dim<k>``

Each finished point is written (arrays, then columns, status last) and flushed, so a file
survives SIGKILL with every finished row. Live reading (no SWMR, whose crashed files ordinary
readers cannot open): the writer opens the file only while it writes a row and closes it after
(~3 ms), so readers (``read_table``, ``rodsweep status``/``export``, xarray) open it between
rows under HDF5's shared lock and wait up to ``READ_WAIT_S`` for a row in progress. A sweep
holds an exclusive ``flock`` on ``<path>.lock`` while it runs (a second sweep on the same file
is refused with the holder's pid and host); root attribute ``writing_pid`` is set meanwhile.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import math
import os
import platform
import socket
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np

from rodsweep import __version__
from rodsweep.studies import Column

SCHEMA = "rodsweep-results/1"
STR = h5py.string_dtype()
FILL = {"f8": np.nan, "i8": -1, "str": ""}
DTYPE = {"f8": np.float64, "i8": np.int64, "str": STR}


#: seconds a reader waits for a writer to release the file (a row write takes milliseconds)
READ_WAIT_S = 5.0


class StoreError(Exception):
    """A results file that cannot be used as asked (not ours, other configuration...)."""


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def git_revision(where: Path | None = None) -> tuple[str | None, bool | None]:
    """(commit hash, dirty) of the checkout holding the package, or (None, None)."""
    where = where or Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(where), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=5)
        if head.returncode != 0:
            return None, None
        status = subprocess.run(["git", "--no-optional-locks", "-C", str(where), "status",
                                 "--porcelain"], capture_output=True, text=True, timeout=5)
        dirty = bool(status.stdout.strip()) if status.returncode == 0 else None
        return head.stdout.strip(), dirty
    except (OSError, subprocess.SubprocessError):
        return None, None


def _versions() -> dict:
    import numba  # noqa: PLC0415 - only for the version string
    return {"python_version": platform.python_version(), "numpy_version": np.__version__,
            "numba_version": numba.__version__, "h5py_version": h5py.version.version,
            "hdf5_version": h5py.version.hdf5_version}


class SweepWriter:
    """Open (create or resume) the table of one study and write rows into it.

    ``rows`` holds the initial values of the run_id and axis columns (one dict per point).
    With ``resume`` and an existing file whose group holds the same run ids and columns,
    finished rows are kept; otherwise the file is created afresh, but an existing file that is
    not a results file of the same configuration is replaced only with ``force``.

    Live reading: the HDF5 file is open only while a row is written (a few ms); between rows any
    reader (``read_table``, ``rodsweep status``, xarray) can open it under HDF5's shared lock. A
    reader that keeps it open makes :meth:`acquire` wait (``on_wait`` is told). For the whole
    sweep the writer holds an exclusive ``flock`` on ``<path>.lock`` (pid, host, start time
    inside), so that a second sweep cannot write the same file.
    """

    def __init__(self, path: str | Path, *, study: str, columns: tuple[Column, ...], rows: list[dict],
                 config_text: str, config_resolved: dict, resume: bool = False,
                 argv: list[str] | None = None, force: bool = False, on_wait=None):
        self.path, self.study = Path(path), study
        self.columns = {c.name: c for c in columns}
        self.on_wait = on_wait
        self._f: h5py.File | None = None
        run_ids = [r["run_id"] for r in rows]
        _check_target(self.path)
        self._lock = _WriterLock(self.path)
        try:
            if resume and self.path.exists():
                f = self._open_existing(run_ids)
                self._f = f
                g = f[study]
                g.attrs["n_resumes"] = int(g.attrs.get("n_resumes", 0)) + 1
                g.attrs["finished_utc"] = ""
            else:
                if self.path.exists() and not force:
                    _refuse_overwrite(self.path, study, run_ids)
                try:
                    self.path.parent.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise StoreError(f"{self.path}: cannot create its directory ({_why(exc)})") from None
                self._f = _open_h5(self.path, "w")
                self._create(self._f, rows, config_text, config_resolved, argv)
            self._f.attrs["writing_pid"] = self._lock.pid
            self.release()
        except BaseException:
            self._close_handle()
            self._lock.release()
            raise

    @property
    def g(self) -> h5py.Group:
        """The study group (the file must be acquired)."""
        return self.acquire()[self.study]

    # -- the file handle: open only while writing
    def acquire(self, wait_s: float = 600.0) -> h5py.File:
        """The open file, opening it if needed; waits while a reader holds it (up to ``wait_s``)."""
        if self._f is not None and self._f.id.valid:
            return self._f
        t0, told = time.monotonic(), -math.inf
        while True:
            try:
                self._f = h5py.File(self.path, "a")
                return self._f
            except OSError as exc:
                if not _is_lock_error(exc):
                    raise StoreError(f"{self.path}: cannot open for writing ({_why(exc)})") from None
                waited = time.monotonic() - t0
                if waited > wait_s:
                    raise StoreError(f"{self.path}: another program kept the file open for "
                                     f"{wait_s:.0f} s; the sweep cannot write its rows") from None
                if self.on_wait is not None and waited - told >= 30:
                    told = waited
                    self.on_wait(f"{self.path}: another program holds the file open (HDF5 lock); "
                                 "the sweep waits to write its next row (close the file, e.g. "
                                 "ds.close() in xarray)")
                time.sleep(0.05)

    def release(self) -> None:
        """Flush and close the file (readers may open it until the next write)."""
        if self._f is not None and self._f.id.valid:
            self._f.flush()
            self._f.close()
        self._f = None

    def _close_handle(self):
        try:
            if self._f is not None and self._f.id.valid:
                self._f.close()
        except Exception:  # noqa: BLE001 - closing on an error path; the first error is reported
            pass
        self._f = None

    # -- creation
    def _create(self, f, rows, config_text, config_resolved, argv):
        commit, dirty = git_revision()
        f.attrs.update({"schema": SCHEMA, "rodsweep_version": __version__, "git_commit": commit or "",
                        "git_dirty": -1 if dirty is None else int(dirty), "created_utc": utc_now(),
                        "hostname": socket.gethostname(), "argv": json.dumps(argv or sys.argv),
                        **_versions()})
        prov = f.create_group("provenance")
        prov.create_dataset("config_yaml", data=config_text, dtype=STR)
        prov.create_dataset("config_resolved_json", data=json.dumps(config_resolved), dtype=STR)
        prov.attrs["config_sha256"] = hashlib.sha256(config_text.encode()).hexdigest()
        g = f.create_group(self.study)
        n = len(rows)
        g.attrs.update({"study": self.study, "columns": json.dumps(list(self.columns)),
                        "n_points": n, "n_done": 0, "n_failed": 0, "started_utc": utc_now(),
                        "finished_utc": "", "wall_s": np.nan, "warm_up_s": np.nan, "n_resumes": 0})
        run = g.create_dataset("run", data=np.arange(n, dtype=np.int64))
        run.make_scale("run")
        for col in self.columns.values():
            ds = g.create_dataset(col.name, shape=(n,), dtype=DTYPE[col.kind],
                                  fillvalue=None if col.kind == "str" else FILL[col.kind])
            if col.kind == "str":
                ds[...] = np.array([""] * n, dtype=object)
            ds.attrs["units"], ds.attrs["long_name"] = col.units, col.long_name
            ds.dims[0].attach_scale(run)
        for name in (rows[0] if rows else ()):
            g[name][...] = _column(self.columns[name], [r[name] for r in rows])
        g["status"][...] = np.array(["pending"] * n, dtype=object)

    def _open_existing(self, run_ids) -> h5py.File:
        f = _open_h5(self.path, "a", what="resume")
        if f.attrs.get("schema") != SCHEMA or self.study not in f:
            f.close()
            raise StoreError(f"{self.path}: not a rodsweep results file of study '{self.study}'")
        g = f[self.study]
        stored = [_text(v) for v in g["run_id"][...]]
        if stored != run_ids:
            f.close()
            raise StoreError(f"{self.path}: written by a different study configuration (run ids "
                             "differ); resume with the same study file or choose another -o path")
        if json.loads(g.attrs["columns"]) != list(self.columns):
            f.close()
            raise StoreError(f"{self.path}: written by another rodsweep version (its columns "
                             "differ); rerun without --resume into another -o path")
        return f

    # -- writing
    def statuses(self) -> list[str]:
        return [_text(v) for v in self.g["status"][...]]

    def table(self) -> dict[str, np.ndarray]:
        """The current table (strings as str)."""
        return _table_of(self.g)

    def write_row(self, idx: int, row: dict, arrays: dict | None = None,
                  units: dict | None = None, flat: bool = False) -> None:
        """Write the values of one point (unknown keys ignored), status last, flush and close.

        ``arrays`` go to ``arrays/<run_id>/`` or, with ``flat``, directly into the study group
        (one-point simulate); ``units`` maps array name -> units attribute.
        """
        f = self.acquire()
        g = f[self.study]
        attrs = {k: {"units": str(u)} for k, u in (units or {}).items()}
        if arrays and flat:
            write_trajectory(f, self.study, arrays, attrs)
        elif arrays:
            write_arrays(g, f"arrays/{_text(g['run_id'][idx])}", arrays, attrs)
        for name, value in row.items():
            if name in self.columns and name != "status":
                g[name][idx] = _cell(self.columns[name], value)
        if "status" in row:
            g["status"][idx] = row["status"]
        self._count(g)
        self.release()

    def _count(self, g):
        status = [_text(v) for v in g["status"][...]]
        g.attrs["n_done"] = status.count("done")
        g.attrs["n_failed"] = status.count("failed")

    def set_attrs(self, **attrs) -> None:
        self.g.attrs.update(attrs)
        self.release()

    def close(self, wall_s: float | None = None) -> None:
        """Final counts and times; releases the file and the writer lock."""
        if self._lock.released:
            return
        try:
            f = self.acquire(wait_s=10.0)
            g = f[self.study]
            self._count(g)
            g.attrs["finished_utc"] = utc_now()
            if wall_s is not None:
                g.attrs["wall_s"] = float(wall_s)
            if "writing_pid" in f.attrs:
                del f.attrs["writing_pid"]
            self.release()
        finally:
            self._close_handle()
            self._lock.release()


class _WriterLock:
    """Exclusive ``flock`` on ``<results>.lock`` for the lifetime of a sweep (released by the OS
    if the process dies); the file says who holds it."""

    def __init__(self, path: Path):
        self.path, self.pid, self.released = lock_path(path), os.getpid(), False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError(f"{path}: cannot write here ({_why(exc)})") from None
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_lock(self.path)
            os.close(self.fd)
            self.released = True
            raise StoreError(f"{path}: a running sweep is writing this file ({holder}); wait for "
                             "it to finish, or choose another -o path") from None
        except OSError:
            pass    # a filesystem without flock: HDF5's own lock still refuses a second writer
        os.ftruncate(self.fd, 0)
        os.write(self.fd, json.dumps({"pid": self.pid, "host": socket.gethostname(),
                                      "started_utc": utc_now()}).encode())

    def release(self):
        if self.released:
            return
        self.released = True
        try:
            self.path.unlink()
        except OSError:
            pass
        os.close(self.fd)


def lock_path(path: str | Path) -> Path:
    """The writer-lock file of a results file: ``<path>.lock``."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


def _read_lock(path: Path) -> str:
    try:
        info = json.loads(path.read_text() or "{}")
        return f"pid {info['pid']} on {info['host']}, started {info['started_utc']}"
    except (OSError, ValueError, KeyError):
        return "see " + str(path)


def writer_running(path: str | Path) -> str | None:
    """Who is writing ``path`` (a sweep holding its lock), or None."""
    lp = lock_path(path)
    try:
        fd = os.open(lp, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    except BlockingIOError:
        return _read_lock(lp)
    except OSError:
        return None
    finally:
        os.close(fd)


def _why(exc: OSError) -> str:
    if isinstance(exc, PermissionError) or getattr(exc, "errno", None) == errno.EACCES:
        return "permission denied"
    text = exc.strerror or str(exc)
    return text.split("\n")[0][:160]


def _is_lock_error(exc: OSError) -> bool:
    return exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK) or "unable to lock file" in str(exc)


def _check_target(path: Path) -> None:
    """Refuse -o paths that cannot hold a results file, before any work."""
    if path.is_dir():
        raise StoreError(f"{path}: is a directory; -o needs a file path, e.g. {path / 'results.h5'}")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise StoreError(f"{path}: {parent} is not a directory")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise StoreError(f"{path}: cannot write in {parent} (permission denied)")
            break
    if path.exists() and not os.access(path, os.W_OK):
        raise StoreError(f"{path}: cannot write (permission denied)")


def _open_h5(path: Path, mode: str, what: str = "write") -> h5py.File:
    try:
        return h5py.File(path, mode)
    except OSError as exc:
        if _is_lock_error(exc):
            raise StoreError(f"{path}: another program has the file open (HDF5 lock); close it "
                             "or choose another -o path") from None
        raise StoreError(f"{path}: cannot open for {what} ({_why(exc)})") from None


def _refuse_overwrite(path: Path, study: str, run_ids: list[str]) -> None:
    """StoreError unless ``path`` is a results file of this very configuration."""
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        if _is_lock_error(exc):
            raise StoreError(f"{path}: another program has the file open (HDF5 lock); close it "
                             "or choose another -o path") from None
        raise StoreError(f"{path}: exists and is not a rodsweep results file; pass --force to "
                         "replace it, or choose another -o path") from None
    with f:
        if f.attrs.get("schema") != SCHEMA:
            raise StoreError(f"{path}: exists and is not a rodsweep results file; pass --force "
                             "to replace it, or choose another -o path")
        found = [k for k in f if k != "provenance" and "columns" in f[k].attrs]
        if study not in found:
            raise StoreError(f"{path}: holds the results of a '{', '.join(found) or '?'}' study; "
                             "pass --force to replace it, or choose another -o path")
        stored = [_text(v) for v in f[study]["run_id"][...]]
        if stored != run_ids:
            raise StoreError(f"{path}: holds the results of another '{study}' configuration "
                             f"({len(stored)} points, created {f.attrs.get('created_utc', '?')}); "
                             "pass --force to replace it, --resume only continues the same "
                             "configuration, or choose another -o path")


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _cell(col: Column, value):
    if col.kind == "f8":
        return np.nan if value is None else float(value)
    if col.kind == "i8":
        return FILL["i8"] if value is None else int(value)
    return "" if value is None else str(value)


def _column(col: Column, values: list):
    cells = [_cell(col, v) for v in values]
    return np.array(cells, dtype=object if col.kind == "str" else DTYPE[col.kind])


def write_arrays(parent: h5py.Group, name: str, arrays: dict, attrs: dict | None = None,
                 dims: dict | None = None) -> h5py.Group:
    """Write ``arrays`` (name -> array-like) into group ``parent/name`` (replaced if present).

    ``attrs`` maps array name -> dict of attributes (e.g. ``{"x": {"units": "m"}}``). When the
    group holds ``t``, it becomes a dimension scale and axis 0 of every array as long as ``t`` is
    attached to it; other axes get scales ``<array>_dim<k>`` (so xarray/h5netcdf can read them).
    ``dims`` may name the axes explicitly: array name -> tuple of dimension names.
    """
    if name in parent:
        del parent[name]
    g = parent.require_group(name) if name else parent
    _write_scaled(g, arrays, attrs or {}, dims or {})
    return g


def _write_scaled(g: h5py.Group, arrays: dict, attrs: dict, dims: dict) -> None:
    data = {k: np.asarray(v) for k, v in arrays.items()}
    for key, value in data.items():
        if key in g:
            del g[key]
        g.create_dataset(key, data=value)
        g[key].attrs.update(attrs.get(key, {}))
    scales = {}
    if "t" in data and data["t"].ndim == 1:
        g["t"].make_scale("t")
        scales["t"] = g["t"]
    for key, value in data.items():
        if key == "t" and "t" in scales:
            continue
        names = dims.get(key) or tuple(
            "t" if (k == 0 and "t" in scales and n == len(data["t"])) else f"{key}_dim{k}"
            for k, n in enumerate(value.shape))
        for k, dim in enumerate(names):
            if dim not in scales:
                if dim in g and g[dim].shape != (value.shape[k],):
                    del g[dim]
                if dim not in g:
                    g.create_dataset(dim, data=np.arange(value.shape[k], dtype=np.int64))
                g[dim].make_scale(dim)
                scales[dim] = g[dim]
            g[key].dims[k].attach_scale(scales[dim])


def write_trajectory(target, group: str, arrays: dict, attrs: dict | None = None) -> None:
    """Write trajectory datasets (t, E_B, E_K, W_F, D, x, y, theta, tension, points) directly
    into ``/<group>/`` of ``target`` (an open h5py.File or a path, opened for appending)."""
    if isinstance(target, (str, Path)):
        with h5py.File(target, "a") as f:
            write_trajectory(f, group, arrays, attrs)
        return
    g = target.require_group(group)
    clash = set(json.loads(g.attrs.get("columns", "[]"))) & set(arrays) | {"run", "arrays"} & set(arrays)
    if clash:
        raise StoreError(f"trajectory names {sorted(clash)} clash with the table of /{group}")
    _write_scaled(g, arrays, attrs or {}, {})
    target.flush()


# --------------------------------------------------------------------------- readers
def studies_in(path: str | Path) -> list[str]:
    """Study groups present in a results file."""
    with _open_read(path) as f:
        return [k for k in f if k != "provenance" and "columns" in f[k].attrs]


def read_table(path: str | Path, study: str | None = None) -> tuple[dict[str, np.ndarray], dict]:
    """(columns, group attrs) of a study table, plain h5py; strings come back as ``str``.

    ``study`` may be omitted when the file holds one study.
    """
    with _open_read(path) as f:
        g = f[_pick(f, path, study)]
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in g.attrs.items()}
        return _table_of(g), attrs


def _table_of(g: h5py.Group) -> dict[str, np.ndarray]:
    table = {}
    for name in json.loads(g.attrs["columns"]):
        ds = g[name]
        values = ds[...]
        table[name] = (np.array([_text(v) for v in values], dtype=object)
                       if h5py.check_string_dtype(ds.dtype) else values)
    return table


def read_units(path: str | Path, study: str | None = None) -> dict[str, tuple[str, str]]:
    """Column name -> (units, long_name) of a study table."""
    with _open_read(path) as f:
        g = f[_pick(f, path, study)]
        return {n: (_text(g[n].attrs.get("units", "")), _text(g[n].attrs.get("long_name", "")))
                for n in json.loads(g.attrs["columns"])}


def read_status(path: str | Path) -> dict:
    """State of a results file, also while a sweep writes it: per study the counts by status
    (and by ``quality`` where the table has one), points, start and finish times, and who is
    writing it (``writer``: "pid N on HOST, started T" or None)."""
    out = {"path": str(path), "writer": writer_running(path), "studies": {}}
    with _open_read(path) as f:
        for name in [k for k in f if k != "provenance" and "columns" in f[k].attrs]:
            g = f[name]
            status = [_text(v) for v in g["status"][...]]
            info = {"n_points": int(g.attrs["n_points"]), "status": {s: status.count(s) for s in
                                                                     dict.fromkeys(status)},
                    "started_utc": _text(g.attrs.get("started_utc", "")),
                    "finished_utc": _text(g.attrs.get("finished_utc", ""))}
            if "quality" in g:
                q = [_text(v) for v, s in zip(g["quality"][...], status) if s == "done"]
                info["quality"] = {k: q.count(k) for k in dict.fromkeys(q)}
            out["studies"][name] = info
    return out


def read_arrays(path: str | Path, study: str, run_id: str | None = None) -> dict[str, np.ndarray]:
    """Per-point arrays of ``run_id`` (``/<study>/arrays/<run_id>``); without ``run_id`` the
    trajectory written directly under ``/<study>/`` (one-point simulate), else {}."""
    with _open_read(path) as f:
        g = f[study]
        if run_id is not None:
            sub = g.get(f"arrays/{run_id}")
            return _arrays_of(sub, set()) if sub is not None else {}
        if "t" not in g:
            return {}
        return _arrays_of(g, set(json.loads(g.attrs["columns"])) | {"run"})


def _arrays_of(g: h5py.Group, skip: set) -> dict[str, np.ndarray]:
    """Datasets of ``g`` except ``skip`` and the generated axis scales (``t`` is kept)."""
    return {k: v[...] for k, v in g.items() if isinstance(v, h5py.Dataset) and k not in skip
            and (k == "t" or not v.is_scale)}


def read_provenance(path: str | Path) -> dict:
    """Root attributes plus config text and resolved config; git_commit "" -> None."""
    with _open_read(path) as f:
        out = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}
        out["git_commit"] = out.get("git_commit") or None
        out["config_yaml"] = _text(f["provenance/config_yaml"][()])
        out["config_resolved"] = json.loads(_text(f["provenance/config_resolved_json"][()]))
        out["config_sha256"] = f["provenance"].attrs["config_sha256"]
        return out


def open_xarray(path: str | Path, study: str | None = None):
    """The study table as an ``xarray.Dataset`` (needs xarray and h5netcdf)."""
    import xarray as xr  # noqa: PLC0415 - optional dependency
    if study is None:
        study = _pick(None, path, None)
    return xr.open_dataset(path, group=study, engine="h5netcdf")


def _open_read(path) -> h5py.File:
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no such file")
    if path.is_dir():
        raise StoreError(f"{path}: is a directory, expected an HDF5 results file")
    t0 = time.monotonic()
    while True:
        try:
            f = h5py.File(path, "r")
            break
        except OSError as exc:
            if not _is_lock_error(exc):
                raise StoreError(f"{path}: not a readable HDF5 file ({_why(exc)})") from None
            if time.monotonic() - t0 > READ_WAIT_S:
                holder = writer_running(path)
                who = (f"a running sweep ({holder}) is writing a row and did not release it" if holder
                       else "another program has it open for writing")
                raise StoreError(f"{path}: locked: {who} within {READ_WAIT_S:g} s (HDF5 file "
                                 "lock); try again, or run 'rodsweep status' for the sweep's "
                                 "progress") from None
            time.sleep(0.05)
    if f.attrs.get("schema") != SCHEMA:
        f.close()
        raise StoreError(f"{path}: not a rodsweep results file (schema {SCHEMA} expected)")
    return f


def _pick(f, path, study):
    found = studies_in(path) if f is None else [k for k in f if k != "provenance" and "columns" in f[k].attrs]
    if study is None:
        if len(found) != 1:
            raise StoreError(f"{path}: holds studies {found}; choose one with --study")
        return found[0]
    if study not in found:
        raise StoreError(f"{path}: no study '{study}' (present: {', '.join(found) or 'none'})")
    return study
