"""Design studies at scale: grids and random designs over controls and physical parameters.

:func:`~flapjax.study.run.study` evaluates an analysis at every point of a
:func:`~flapjax.study.design.grid` or :func:`~flapjax.study.design.random_design`
and returns an :class:`xarray.Dataset`; with ``out=`` it writes a zarr store
chunk by chunk and resumes it (:mod:`flapjax.study.store`), shards the points
over local devices and over processes started with ``jax.distributed``.
Modules: ``design`` (designs), ``params`` (design variables → control rows and
per-point vehicles through the preset), ``compute`` (the per-point analyses and
the batched call), ``store`` (the zarr layout, atomic creation and commits),
``dataset`` (xarray views), ``run`` (the driver).
"""
