"""``study``: an analysis at every point of a design, in chunks, resumable, over devices and hosts.

Each chunk of ``chunk`` consecutive design points is one jitted call
(:func:`flapjax.study.compute.evaluate`): the points are split over the local
devices on a mesh axis ``"design"`` (``jax.shard_map``), each device maps its
share in vectorised steps of ``batch`` points (``lax.map``).  With ``out=``
each chunk is committed to the zarr store as soon as it is done
(:mod:`flapjax.study.store`), so a killed study loses at most the chunks in
flight, and ``resume=True`` computes exactly the chunks not yet committed.

Several processes (``jax.distributed.initialize`` before the call; see the
README for the launch) share one store: process 0 creates it, every process
then computes the uncommitted chunks ``k`` with ``k mod P = its index`` among
them and writes them itself (disjoint chunks, disjoint files), and all wait
for each other at the end.  Every process validates the call before anything
is written, so a refused call refuses on all of them and leaves any existing
store untouched.

Chunk size: :data:`CPU_CHUNK` points on CPU, measured by
``benchmarks/study.py`` (chunks of 64, 256, 1024 and 4096 points ran at 23 %,
61 %, 87 % and 92 % of the in-memory rate, chunk k+1 computing while chunk k
is written; a killed study loses under a second of work); on an accelerator ``ACCEL_CHUNK_BATCHES`` vectorised
steps per device, so each call keeps the device busy for many steps.  The
vectorised step ``batch`` is :func:`flapjax.analysis.dispatch.default_chunk`
unless given (1 on CPU, measured fastest there; on an accelerator measure it
with :func:`measure_batch` and pass the best).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from pathlib import Path

import jax
import numpy as np

from flapjax.analysis import dispatch
from flapjax.analysis.averaging import DEFAULT_SAMPLES
from flapjax.study import dataset, params, store
from flapjax.study.compute import array_positions, evaluate, make_analysis
from flapjax.study.design import Design

CPU_CHUNK = 4096
CHECK_BLOCK = 4096  # design points validated at a time (the check's memory stays this size)
ACCEL_CHUNK_BATCHES = 64


class Plan:
    """A validated study: variables, analysis, fingerprint (nothing computed, nothing written)."""

    def __init__(self, vehicle, design, analysis, *, n_samples, method, free, chunk, devices, batch):
        if not isinstance(design, Design):
            raise ValueError("design must come from flapjax.grid(...) or flapjax.random_design(...),"
                             f" got {type(design).__name__}")
        self.vehicle, self.design = vehicle, design
        self.variables = params.resolve(vehicle, design.names)
        for start in range(0, design.size, CHECK_BLOCK):  # in NumPy, block by block
            vehicle.check_controls(self.variables.controls(design.points[start:start + CHECK_BLOCK]),
                                   "of the design" + (f" (from point {start})" if start else ""))
        control_names = [design.names[k] for k in self.variables.control_cols]
        self.analysis = make_analysis(vehicle, analysis, control_names, n_samples=n_samples,
                                      method=method, free=free)
        clash = sorted({o.name for o in self.analysis.outputs} & set(design.names))
        if clash:
            raise ValueError(f"design variable(s) {', '.join(clash)} share a name with an output")
        self.cache: dict = {}
        self.variables.leaves(design.points[:1], 0, self.cache)  # the preset checks the names
        self.positions = (self.variables.rebuild or array_positions(vehicle)
                          if self.variables.param_cols else ())
        rebuild = self.variables.rebuild if self.variables.param_cols else None
        solves = analysis == "trim" or (rebuild is not None and rebuild.solves)
        self.devices = (dispatch.batch_devices(vehicle, devices, solves=solves)
                        or tuple(jax.local_devices()[:1]))
        self.batch = dispatch.default_chunk() if batch is None else int(batch)
        if self.batch < 1:
            raise ValueError(f"batch must be ≥ 1, got {batch!r}")
        self.requested_chunk = None if chunk is None else int(chunk)
        if self.requested_chunk is not None and self.requested_chunk < 1:
            raise ValueError(f"chunk must be ≥ 1 point, got {chunk!r}")
        self.chunk = self.requested_chunk or default_chunk(len(self.devices), self.batch)
        self.chunk = min(self.chunk, design.size)

    def fingerprint(self) -> dict:
        doc = json.dumps(self.analysis.describe(), sort_keys=True).encode()
        return {"design": self.design.fingerprint(),
                "vehicle": params.vehicle_fingerprint(self.vehicle),
                "analysis": hashlib.sha256(doc).hexdigest()[:16]}

    def doc(self) -> dict:
        v = self.variables
        d = self.design
        return {
            "format": store.FORMAT, "fingerprint": self.fingerprint(), "chunk": self.chunk,
            "size": d.size, "names": list(d.names), "kind": d.kind, "dims": list(d.dims),
            "shape": list(d.shape),
            "axes": None if d.axes is None else {n: a.tolist() for n, a in zip(d.names, d.axes,
                                                                                strict=True)},
            "outputs": [o.name for o in self.analysis.outputs],
            "description": {"design": d.describe(),
                            "vehicle": {"name": self.vehicle.name, "preset": v.preset,
                                        "overrides": v.base, "parameters": list(v.param_names)},
                            "analysis": self.analysis.describe()},
        }

    def coords(self) -> dict:
        units = self.variables.units()
        kinds = {self.design.names[c]: "control input" for c in self.variables.control_cols}
        return {n: (self.design.column(n), {"units": units[n],
                                            "long_name": f"{n} ({kinds.get(n, 'parameter')})"})
                for n in self.design.names}

    def compute(self, k: int) -> dict:
        """Results of chunk ``k`` (NumPy)."""
        return fetch(self.launch(k))

    def launch(self, k: int):
        """Start chunk ``k`` (JAX dispatches asynchronously); :func:`fetch` waits for it.

        The rows are padded to a whole chunk (a multiple of the device count),
        so every chunk runs the one compiled program.
        """
        a = k * self.chunk
        pts = self.design.points[a:a + self.chunk]
        m = pts.shape[0]
        n_dev = len(self.devices)
        rows = math.ceil(self.chunk / n_dev) * n_dev
        if m < rows:
            pts = np.concatenate([pts, np.repeat(pts[-1:], rows - m, axis=0)])
        us = self.variables.controls(pts)
        leaves = self.variables.leaves(pts, a, self.cache)
        per_device = max(1, min(self.batch, rows // n_dev))
        out = dispatch.call(evaluate, self.vehicle, leaves, us,
                            static=(self.analysis, self.positions, per_device,
                                    self.devices if n_dev > 1 else ()))
        return m, out


def fetch(launched) -> dict:
    m, out = launched
    return {name: np.asarray(x)[:m] for name, x in out.items()}


def pipelined(plan, chunks, consume) -> None:
    """``consume(k, results)`` for each chunk, chunk k+1 computing while chunk k is consumed."""
    pending = None
    for k in chunks:
        started = (k, plan.launch(k))
        if pending is not None:
            consume(pending[0], fetch(pending[1]))
        pending = started
    if pending is not None:
        consume(pending[0], fetch(pending[1]))


def default_chunk(n_devices: int, batch: int) -> int:
    """Points per committed chunk: :data:`CPU_CHUNK` on CPU, else enough steps per device."""
    if jax.default_backend() == "cpu":
        return max(CPU_CHUNK, n_devices)
    return ACCEL_CHUNK_BATCHES * batch * n_devices


def _sync(name: str) -> None:
    if jax.process_count() > 1:
        from jax.experimental import multihost_utils

        multihost_utils.sync_global_devices(f"flapjax.study {name}")


def _progress_fn(progress, total, done):
    if callable(progress):
        return progress, lambda: None
    if not progress or not getattr(sys.stderr, "isatty", lambda: False)():
        return (lambda d, t: None), lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=done, unit="pt", desc="study", file=sys.stderr, leave=False)
    return (lambda d, t: bar.update(d - bar.n)), bar.close


def study(vehicle, design, analysis="wrench", *, out=None, chunk=None, resume=False,
          progress=True, n_samples: int = DEFAULT_SAMPLES, method: str = "auto", free=None,
          devices=None, batch=None):
    """``analysis`` at every point of ``design`` → :class:`xarray.Dataset`.

    ``analysis``: ``"wrench"``, ``"effectiveness"``, ``"trim"`` or a traceable
    ``f(vehicle, u) -> {name: array}`` (:mod:`flapjax.study.compute`).
    ``design``: :func:`flapjax.grid` or :func:`flapjax.random_design`, over
    control inputs and physical parameters of the vehicle's preset.
    ``out``: a zarr store written chunk by chunk; ``resume=True`` continues it
    (refused, naming what differs, if it was written for another design,
    vehicle or analysis).  ``chunk``: points per committed chunk (default: see
    the module docstring); ``batch``: points per vectorised step; ``devices``:
    the local devices to shard over (default all); ``progress``: ``True`` (a
    bar on a terminal), ``False`` or ``f(done, total)``.  ``free``: the trim's
    free inputs.  The dataset has one dimension per grid axis (or ``design``),
    outputs named as the analysis names them, units in attrs.
    """
    plan = Plan(vehicle, design, analysis, n_samples=n_samples, method=method, free=free,
                chunk=chunk, devices=devices, batch=batch)
    if out is None:
        if jax.process_count() > 1:
            raise ValueError("a study over several processes needs out= (each writes its chunks)")
        return _in_memory(plan, progress)
    return _to_store(plan, Path(out), resume, progress)


def _chunks(plan) -> int:
    return -(-plan.design.size // plan.chunk)


def _in_memory(plan, progress):
    n = _chunks(plan)
    report, close = _progress_fn(progress, plan.design.size, 0)
    parts = []

    def keep(k, results):
        parts.append(results)
        report(min((k + 1) * plan.chunk, plan.design.size), plan.design.size)

    try:
        pipelined(plan, range(n), keep)
    finally:
        close()
    results = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    return dataset.from_results(plan.doc(), plan.coords(), plan.analysis.outputs, results)


def _to_store(plan, out: Path, resume: bool, progress):
    _sync("start")  # every process checks the same state, so all refuse alike (none hangs)
    if out.exists():
        if not resume:
            raise ValueError(f"{out} exists; pass resume=True (--resume) to continue it, or "
                             "remove it to start again")
        doc = store.check_existing(out, plan.doc(), plan.requested_chunk)
        plan.chunk = int(doc["chunk"])
    elif not out.parent.is_dir():
        raise ValueError(f"{out}: folder {out.parent} does not exist (create it first)")
    elif jax.process_index() == 0:
        store.create(out, plan.doc(), plan.coords(), plan.analysis.outputs, plan.design.size,
                     plan.chunk)
    _sync("created")
    writer = store.Writer(out, plan.analysis.outputs)
    done = writer.committed()
    _sync("read")  # nobody commits before every process has read the same record
    todo = [k for k in range(done.size) if not done[k]]
    mine = todo[jax.process_index()::jax.process_count()]
    total = plan.design.size
    count = sum(min(plan.chunk, total - k * plan.chunk) for k in range(done.size) if done[k])
    report, close = _progress_fn(progress, total, count)

    def commit(k, results):
        nonlocal count
        writer.commit(k, k * plan.chunk, results)
        count += min(plan.chunk, total - k * plan.chunk)
        report(count, total)

    try:
        pipelined(plan, mine, commit)
    finally:
        close()
    _sync("done")
    return open_study(out)


def open_study(path):
    """The study stored at ``path`` as an :class:`xarray.Dataset` (grids one dimension per axis).

    Points not yet computed hold NaN (or the variable's fill, e.g. ``status``
    −1); ``attrs["points_done"]`` counts the committed ones.
    """
    doc = store.meta(path)
    if doc is None or doc.get("format") != store.FORMAT:
        raise ValueError(f"{path} is not a flapjax study store")
    return dataset.from_store(path, doc, store.committed(path))


def measure_batch(vehicle, analysis="wrench", candidates=(1, 8, 32, 128, 512), *, points=None,
                  n_samples: int = DEFAULT_SAMPLES, repeat: int = 3) -> dict:
    """Points/s of each vectorised step size in ``candidates`` on the default device.

    Times one chunk of ``points`` (default ``4 × max(candidates)``) nominal
    points after a warm-up call per size; the best size is the study's
    ``batch`` on that device.  Returns ``{batch: points per second}``.
    """
    from flapjax.study.design import grid

    m = int(points or 4 * max(candidates))
    c = vehicle.controls
    j = next(i for i, n in enumerate(c.names) if n not in (vehicle.info.trim_inputs or ()))
    lo, hi = np.asarray(c.ranges)[j]
    design = grid(**{c.names[j]: np.linspace(lo, hi, m)})
    rates = {}
    for b in candidates:
        plan = Plan(vehicle, design, analysis, n_samples=n_samples, method="auto", free=None,
                    chunk=m, devices=None, batch=b)
        jax.block_until_ready(plan.compute(0))
        best = float("inf")
        for _ in range(repeat):
            t = time.perf_counter()
            jax.block_until_ready(plan.compute(0))
            best = min(best, time.perf_counter() - t)
        rates[int(b)] = m / best
    return rates
