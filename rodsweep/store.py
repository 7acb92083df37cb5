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
                                 n_failed, started_utc, finished_utc, wall_s, warm_up_s, n_resumes
        run               int64 (n_points,) dimension scale 0..n-1
        <column>          (n_points,) f8 (NaN fill) | i8 (-1 fill) | vlen str ("" fill),
                          attrs units, long_name; dimension 0 attached to ``run``
        arrays/<run_id>/<name>   per-point arrays returned by run_point in ``_arrays``
    /simulate/t, E_B, ... a one-point ``simulate`` study also writes its arrays here
                          (``write_trajectory``), with dimension scales ``t`` and ``<name>_dim<k>``

Each finished point is written (arrays, then columns, status last) and flushed, so a file
survives SIGKILL with every finished row. While a sweep runs, HDF5 file locking keeps other
processes from opening the file.
"""

from __future__ import annotations

import hashlib
import json
import platform
import socket
import subprocess
import sys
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
    With ``resume`` and an existing file whose group holds the same run ids in the same order,
    finished rows are kept; otherwise the file is created afresh.
    """

    def __init__(self, path: str | Path, *, study: str, columns: tuple[Column, ...], rows: list[dict],
                 config_text: str, config_resolved: dict, resume: bool = False,
                 argv: list[str] | None = None):
        self.path, self.study = Path(path), study
        self.columns = {c.name: c for c in columns}
        run_ids = [r["run_id"] for r in rows]
        if resume and self.path.exists():
            self.f = self._open_existing(run_ids, config_text)
            self.g = self.f[study]
            self.g.attrs["n_resumes"] = int(self.g.attrs.get("n_resumes", 0)) + 1
            self.g.attrs["finished_utc"] = ""
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.f = h5py.File(self.path, "w")
            self._create(rows, config_text, config_resolved, argv)
        self.f.flush()

    # -- creation
    def _create(self, rows, config_text, config_resolved, argv):
        f = self.f
        commit, dirty = git_revision()
        f.attrs.update({"schema": SCHEMA, "rodsweep_version": __version__, "git_commit": commit or "",
                        "git_dirty": -1 if dirty is None else int(dirty), "created_utc": utc_now(),
                        "hostname": socket.gethostname(), "argv": json.dumps(argv or sys.argv),
                        **_versions()})
        prov = f.create_group("provenance")
        prov.create_dataset("config_yaml", data=config_text, dtype=STR)
        prov.create_dataset("config_resolved_json", data=json.dumps(config_resolved), dtype=STR)
        prov.attrs["config_sha256"] = hashlib.sha256(config_text.encode()).hexdigest()
        g = self.g = f.create_group(self.study)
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
            self.g[name][...] = _column(self.columns[name], [r[name] for r in rows])
        self.g["status"][...] = np.array(["pending"] * n, dtype=object)

    def _open_existing(self, run_ids, config_text) -> h5py.File:
        try:
            f = h5py.File(self.path, "a")
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot open for resume ({exc})") from None
        if f.attrs.get("schema") != SCHEMA or self.study not in f:
            f.close()
            raise StoreError(f"{self.path}: not a rodsweep results file of study '{self.study}'")
        stored = [_text(v) for v in f[self.study]["run_id"][...]]
        if stored != run_ids:
            f.close()
            raise StoreError(f"{self.path}: written by a different study configuration (run ids "
                             "differ); resume with the same study file or choose another -o path")
        return f

    # -- writing
    def statuses(self) -> list[str]:
        return [_text(v) for v in self.g["status"][...]]

    def write_row(self, idx: int, row: dict, arrays: dict | None = None,
                  units: dict | None = None, flat: bool = False) -> None:
        """Write the values of one point (unknown keys ignored), status last, then flush.

        ``arrays`` go to ``arrays/<run_id>/`` or, with ``flat``, directly into the study group
        (one-point simulate); ``units`` maps array name -> units attribute.
        """
        attrs = {k: {"units": str(u)} for k, u in (units or {}).items()}
        if arrays and flat:
            write_trajectory(self.f, self.study, arrays, attrs)
        elif arrays:
            write_arrays(self.g, f"arrays/{_text(self.g['run_id'][idx])}", arrays, attrs)
        for name, value in row.items():
            if name in self.columns and name != "status":
                self.g[name][idx] = _cell(self.columns[name], value)
        if "status" in row:
            self.g["status"][idx] = row["status"]
        self._count()
        self.f.flush()

    def _count(self):
        status = self.statuses()
        self.g.attrs["n_done"] = status.count("done")
        self.g.attrs["n_failed"] = status.count("failed")

    def set_attrs(self, **attrs) -> None:
        self.g.attrs.update(attrs)
        self.f.flush()

    def close(self, wall_s: float | None = None) -> None:
        if not self.f.id.valid:
            return
        self._count()
        self.g.attrs["finished_utc"] = utc_now()
        if wall_s is not None:
            self.g.attrs["wall_s"] = float(wall_s)
        self.f.close()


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
        names = json.loads(g.attrs["columns"])
        table = {}
        for name in names:
            ds = g[name]
            values = ds[...]
            table[name] = (np.array([_text(v) for v in values], dtype=object)
                           if h5py.check_string_dtype(ds.dtype) else values)
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in g.attrs.items()}
        return table, attrs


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
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise StoreError(f"{path}: not a readable HDF5 file ({exc})") from None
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
