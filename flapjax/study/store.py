"""A study on disk: one zarr (v3) store, written chunk by chunk, readable by plain xarray.

Layout (every array with ``dimension_names``, so ``xarray.open_zarr`` shows
named dimensions without flapjax)::

    <name> …              (design,)            each design variable, SI, ``units`` in attrs
    output, input         (output,), (input,)  names of the wrench components / inputs
    <output> …            (design, …)          results, ``units`` in attrs, NaN (or the
                                               variable's fill) where not yet computed
    _study/committed      (n_chunks,)          1 where a chunk is committed

Points are stored flat along ``design`` in the design's order (a grid in C
order; the dimension has no index array, which would cost memory growing with
the design when read); :func:`flapjax.study.run.open_study` gives a grid back one dimension
per axis.  The root attribute ``flapjax_study`` holds the fingerprint
(design, vehicle, analysis), the chunk size and a description.

Writing: the store is created complete (metadata, coordinates, no results) in
a temporary folder beside ``out`` and renamed onto it, so a store either
exists whole or not at all.  A chunk is committed by writing its rows of
every result (whole zarr chunks, each file written atomically by zarr), then
its entry of ``_study/committed`` (one small file per chunk, atomic).  A
process killed mid-chunk leaves that chunk uncommitted; resuming recomputes
it, overwriting the same files.  Processes write disjoint chunks and their
own committed entries, so no file is written by two processes.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np

FORMAT = "flapjax-study-1"
WRITE_CHUNKS = 16  # zarr chunks of a coordinate written per call


def _zarr():
    import zarr

    return zarr


def meta(path) -> dict | None:
    """The ``flapjax_study`` attribute of the store at ``path`` (``None`` if it has none)."""
    zarr = _zarr()
    try:
        group = zarr.open_group(str(path), mode="r")
    except (FileNotFoundError, ValueError, KeyError, OSError):
        return None
    doc = group.attrs.get("flapjax_study")
    return dict(doc) if doc is not None else None


def check_existing(path, new: dict, chunk: int | None) -> dict:
    """Read-only: the stored metadata if the store at ``path`` was written for the study ``new``.

    ``new``: the metadata this call would write; the first of design, vehicle
    and analysis whose fingerprint differs is named, with both descriptions.
    """
    doc = meta(path)
    if doc is None or doc.get("format") != FORMAT:
        raise ValueError(f"{path} exists but is not a flapjax study store; choose another --out")
    for part in ("design", "vehicle", "analysis"):
        if doc["fingerprint"].get(part) != new["fingerprint"][part]:
            raise ValueError(
                f"cannot resume {path}: it was written for another {part} (stored: "
                f"{_short(doc['description'].get(part))}; this call: "
                f"{_short(new['description'][part])})")
    if chunk is not None and int(chunk) != int(doc["chunk"]):
        raise ValueError(f"cannot resume {path}: it was written in chunks of {doc['chunk']} "
                         f"points, not {chunk}; leave chunk unset to continue")
    return doc


def _short(what) -> str:
    text = what if isinstance(what, str) else json.dumps(what, sort_keys=True)
    return text if len(text) < 160 else text[:157] + "..."


def create(path, doc: dict, coords: dict, outputs, n_points: int, chunk: int) -> None:
    """Write the empty store at ``path`` (which must not exist) in one rename.

    ``coords``: name → (values, attrs) of the design variables; ``outputs``:
    :class:`~flapjax.study.compute.Output` s.
    """
    zarr = _zarr()
    path = Path(path)
    if not path.parent.is_dir():
        raise FileNotFoundError(2, f"folder {path.parent} does not exist", str(path))
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        root = zarr.open_group(str(tmp), mode="w", zarr_format=3)
        root.attrs["flapjax_study"] = doc
        for name, (values, attrs) in coords.items():
            a = root.create_array(name, shape=(n_points,), chunks=(chunk,), dtype="float64",
                                  dimension_names=["design"], attributes=attrs)
            step = chunk * WRITE_CHUNKS  # a bounded slice at a time, whatever the design's size
            for start in range(0, n_points, step):
                a[start:start + step] = np.ascontiguousarray(values[start:start + step])
        labels = {}
        for out in outputs:
            labels.update({d: v for d, v in out.dims})
        for dim, values in labels.items():
            values = np.asarray(values)
            a = root.create_array(dim, shape=values.shape, chunks=values.shape,
                                  dtype=str if values.dtype.kind in "US" else values.dtype,
                                  dimension_names=[dim])
            a[:] = values
        names = " ".join(coords)
        for out in outputs:
            extra = tuple(len(v) for _, v in out.dims)
            attrs = {"units": out.unit, "coordinates": names, **dict(out.attrs)}
            root.create_array(out.name, shape=(n_points, *extra), chunks=(chunk, *extra),
                              dtype=out.dtype, fill_value=out.fill,
                              dimension_names=["design", *(d for d, _ in out.dims)],
                              attributes=attrs)
        n_chunks = -(-n_points // chunk)
        state = root.create_group("_study")
        state.create_array("committed", shape=(n_chunks,), chunks=(1,), dtype="uint8",
                           fill_value=0, dimension_names=["chunk"])
        with warnings.catch_warnings():  # "not part of the v3 specification": xarray reads it
            warnings.simplefilter("ignore")
            zarr.consolidate_metadata(str(tmp))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


class Writer:
    """Commits chunks of results into an existing store."""

    def __init__(self, path, outputs):
        zarr = _zarr()
        self.root = zarr.open_group(str(path), mode="r+", use_consolidated=False)
        self.arrays = {o.name: self.root[o.name] for o in outputs}
        self.committed_array = self.root["_study/committed"]

    def committed(self) -> np.ndarray:
        return np.asarray(self.committed_array[:], dtype=bool)

    def commit(self, index: int, start: int, results: dict) -> None:
        """Write one chunk's rows of every output, then mark chunk ``index`` committed."""
        for name, a in self.arrays.items():
            values = np.asarray(results[name])
            a[start:start + values.shape[0]] = values.astype(a.dtype, copy=False)
        self.committed_array[index] = 1


def committed(path) -> np.ndarray:
    zarr = _zarr()
    return np.asarray(zarr.open_array(str(Path(path) / "_study" / "committed"), mode="r")[:],
                      dtype=bool)
