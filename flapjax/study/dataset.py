"""Study results as :class:`xarray.Dataset`: flat along ``design`` on disk, one dimension per grid axis.

Both the in-memory result and a store read back go through
:func:`shaped`, so they are the same dataset: coordinates are the design
variables (``units`` and ``long_name`` in attrs), data variables the
analysis's outputs, attributes the vehicle, analysis, design and
``points_done`` / ``points_total``.
"""

from __future__ import annotations

import json

import numpy as np


def _attrs(doc: dict, done: int) -> dict:
    desc = doc["description"]
    return {"vehicle": desc["vehicle"]["name"], "analysis": desc["analysis"]["analysis"],
            "n_samples": desc["analysis"]["n_samples"], "design": desc["design"],
            "points_done": int(done), "points_total": int(doc["size"]),
            "flapjax_study": json.dumps(doc, sort_keys=True)}


def from_results(doc: dict, coords: dict, outputs, results: dict):
    """The dataset of an in-memory study (``results``: output name → ``(size, …)`` arrays)."""
    import xarray as xr

    labels = {d: np.asarray(v) for o in outputs for d, v in o.dims}
    data = {o.name: (("design", *(d for d, _ in o.dims)), np.asarray(results[o.name]),
                     {"units": o.unit, **dict(o.attrs)}) for o in outputs}
    flat = xr.Dataset(
        data,
        coords={**{n: ("design", v, a) for n, (v, a) in coords.items()},
                **{d: (d, v) for d, v in labels.items()}},
        attrs=_attrs(doc, doc["size"]),
    )
    return shaped(flat, doc)


def from_store(path, doc: dict, committed: np.ndarray):
    import xarray as xr

    flat = xr.open_zarr(str(path), consolidated=True)  # lazy: read when used
    rows = np.repeat(committed, doc["chunk"])[: doc["size"]]
    if doc["kind"] == "grid" or not rows.all():
        flat = flat.load()
    if not rows.all():  # a chunk written but not committed (killed mid-commit) reads as not done
        for v in flat.data_vars.values():  # the stores' fills: NaN, -1 (integers), False
            v.values[~rows] = {"f": np.nan, "b": False}.get(v.dtype.kind, -1)
    flat.attrs = _attrs(doc, int(rows.sum()))
    return shaped(flat, doc)


def shaped(flat, doc: dict):
    """A grid's flat dataset with one dimension per axis (a random design's unchanged)."""
    import xarray as xr

    for name in flat.variables:  # attribute tuples read back as lists
        flat[name].attrs = {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in flat[name].attrs.items()}
    if doc["kind"] != "grid":
        return flat
    names, shape = tuple(doc["names"]), tuple(doc["shape"])
    coords = {n: (n, np.asarray(doc["axes"][n]), flat[n].attrs) for n in names}
    coords.update({d: flat[d] for d in flat.dims if d != "design"})
    data = {k: ((*names, *v.dims[1:]), v.values.reshape(*shape, *v.shape[1:]), v.attrs)
            for k, v in flat.data_vars.items()}
    return xr.Dataset(data, coords=coords, attrs=flat.attrs)


def summary(ds) -> dict:
    """What ``flapjax study --info`` prints: design, done/total, failures."""
    doc = json.loads(ds.attrs["flapjax_study"])
    out = {"vehicle": ds.attrs["vehicle"], "analysis": ds.attrs["analysis"],
           "design": ds.attrs["design"], "dims": dict(ds.sizes),
           "points_done": ds.attrs["points_done"], "points_total": ds.attrs["points_total"],
           "chunk": doc["chunk"], "outputs": doc["outputs"],
           "coordinates": {n: {"units": ds[n].attrs.get("units", ""),
                               "min": float(ds[n].min()), "max": float(ds[n].max())}
                           for n in doc["names"]}}
    if "status" in ds:
        status = ds["status"].values.reshape(-1)
        meanings = ds["status"].attrs.get("flag_meanings", "").split()
        values = list(ds["status"].attrs.get("flag_values", []))
        name = dict(zip(values, meanings, strict=False))
        computed = status[status >= 0]
        failed = computed[computed != 0]
        out["failures"] = int(failed.size)
        out["failures_by_status"] = {name.get(int(v), str(v)): int((failed == v).sum())
                                     for v in np.unique(failed)}
    else:
        bad = [k for k, v in ds.data_vars.items() if v.dtype.kind == "f"
               and bool(np.any(~np.isfinite(v.values)))]
        out["non_finite_outputs"] = bad if out["points_done"] == out["points_total"] else \
            "(incomplete: not-yet-computed points hold NaN)"
    return out
