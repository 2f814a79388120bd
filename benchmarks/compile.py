"""Benchmark: where the first call of each analysis spends its time (tracing, lowering, XLA).

For every preset and analysis (the cycle average, the effectiveness matrix,
hover trim, linearisation about it, 0.1 s of free flight from it, the periodic
hover orbit), two fresh processes run the same code against one compilation
cache folder: the first with the folder empty (cold), the second with what the
first left there (warm).  In each, JAX's monitoring events give the time spans
of tracing to jaxprs, lowering to StableHLO and the backend compile (a
persistent-cache read counts as compile).  Each instant counts once, in the
innermost stage: a jit traced inside a jit, or an eager operation compiled while
tracing, is not counted twice.  "other" is the rest of the call: running the programs,
Python, eager dispatch.  Prerequisites (the trim that linearisation,
simulation and the orbit start from) run first in the same process and are
not counted; what they compiled is reused.

The cache keeps every program, whatever its compile time, as the command
line's does (``--cache-min-s 1`` for what ``FLAPJAX_CACHE_DIR`` gives a
script); a program that calls back to the host is never written.

    python benchmarks/compile.py                      # every preset and analysis (about 15 min)
    python benchmarks/compile.py --quick              # hawkmoth and robobee: average, effectiveness, trim
    python benchmarks/compile.py --preset robobee --analysis trim linearise
    python benchmarks/compile.py --markdown           # the table as the README prints it

An analysis a preset does not offer (its call raises) shows its error's first words.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

PRESETS = ("hawkmoth", "robobee", "samara", "split_cycle_mav", "bat")
ANALYSES = ("average", "effectiveness", "trim", "linearise", "simulate", "periodic")
NEEDS_TRIM = ("linearise", "simulate", "periodic")
QUICK = dict(presets=("hawkmoth", "robobee"), analyses=("average", "effectiveness", "trim"))
EVENTS = {
    "trace": "/jax/core/compile/jaxpr_trace_duration",
    "lower": "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "compile": "/jax/core/compile/backend_compile_duration",
}


# --- the child: one analysis, timed -------------------------------------------------------------


def _union(spans):
    """Total length of a set of (start, end) intervals, overlaps counted once."""
    total, end = 0.0, -float("inf")
    for a, b in sorted(spans):
        if b > end:
            total += b - max(a, end)
            end = b
    return total


def child(preset: str, analysis: str, n_samples: int) -> dict:
    t0 = time.perf_counter()
    import jax
    from jax import monitoring

    import flapjax

    # importing flapjax after JAX sets its own threshold (1 s) through JAX's config
    jax.config.update("jax_persistent_cache_min_compile_time_secs",
                      float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]))
    jax.block_until_ready(jax.numpy.ones(1) + 1)
    t_import = time.perf_counter() - t0

    spans = {k: [] for k in EVENTS}
    counts = {"programs": 0, "cache_hits": 0, "cache_misses": 0}
    names = {v: k for k, v in EVENTS.items()}

    def on_span(event, start, end, **_):
        if event in names:
            spans[names[event]].append((start, end))
            counts["programs"] += event == EVENTS["compile"]

    def on_event(event, **_):
        if event == "/jax/compilation_cache/cache_hits":
            counts["cache_hits"] += 1
        elif event == "/jax/compilation_cache/cache_misses":
            counts["cache_misses"] += 1

    monitoring.register_event_time_span_listener(on_span)
    monitoring.register_event_listener(on_event)

    t = time.perf_counter()
    v = flapjax.vehicle(preset)
    t_build = time.perf_counter() - t

    kw = {}
    if preset == "bat":
        from flapjax.vehicles.bat import flight_velocity

        kw["velocity_b"] = flight_velocity(v)

    def run_trim():
        return flapjax.hover_trim(v, n_samples=n_samples)

    t = time.perf_counter()
    trim = run_trim() if analysis in NEEDS_TRIM else None
    t_prereq = time.perf_counter() - t
    for k in spans:
        spans[k].clear()
    counts.update(programs=0, cache_hits=0, cache_misses=0)

    def x0():
        if preset == "bat":
            from flapjax.vehicles.bat.flight import level_flight_state

            return level_flight_state(v)
        return None

    calls = {
        "average": lambda: flapjax.averaged_wrench(v, None, n_samples, **kw),
        "effectiveness": lambda: flapjax.control_effectiveness(v, None, n_samples, **kw).matrix,
        "trim": lambda: run_trim().u,
        "linearise": lambda: flapjax.linearize(v, trim).A,
        "simulate": lambda: flapjax.simulate(v, x0(), 0.1, u=trim.u).position_w,
        "periodic": lambda: flapjax.periodic_orbit(v, trim.u, free=trim.free,
                                                   attitude_wb=trim.attitude_wb).multipliers,
    }
    t = time.perf_counter()
    error = None
    try:
        jax.block_until_ready(calls[analysis]())
    except Exception as exc:  # the preset does not offer it
        error = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:70]
    t_call = time.perf_counter() - t
    # exclusive shares: an eager op compiled while tracing counts as compile, not trace
    xla = _union(spans["compile"])
    below = _union(spans["compile"] + spans["lower"])
    every = _union(spans["compile"] + spans["lower"] + spans["trace"])
    share = dict(trace=every - below, lower=below - xla, compile=xla, all=every)
    return dict(preset=preset, analysis=analysis, error=error, import_s=t_import,
                build_s=t_build, prereq_s=t_prereq, call_s=t_call, **{f"{k}_s": x for k, x in
                                                                      share.items()}, **counts)


# --- the parent: cold and warm processes per cell -----------------------------------------------


def measure(preset, analysis, n_samples, cache_min_s):
    with tempfile.TemporaryDirectory(prefix="flapjax-compile-") as cache:
        env = {**os.environ, "FLAPJAX_CACHE_DIR": cache,
               "JAX_COMPILATION_CACHE_DIR": cache,
               "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": str(cache_min_s)}
        out = []
        for _ in ("cold", "warm"):
            t = time.perf_counter()
            proc = subprocess.run([sys.executable, __file__, "--child", preset, analysis,
                                   "--samples", str(n_samples)], env=env, capture_output=True,
                                  text=True)
            wall = time.perf_counter() - t
            if proc.returncode != 0:
                raise RuntimeError(f"{preset} {analysis}: {proc.stderr.strip()[-2000:]}")
            doc = json.loads(proc.stdout.strip().splitlines()[-1])
            doc["process_s"] = wall
            out.append(doc)
            if doc["error"]:
                break
        entries = sum(len(f) for _, _, f in os.walk(cache))
        size = sum(os.path.getsize(os.path.join(d, x)) for d, _, f in os.walk(cache) for x in f)
    return dict(cold=out[0], warm=out[1] if len(out) > 1 else None, cache_files=entries,
                cache_kb=size / 1024)


def fmt_row(r):
    c, w = r["cold"], r["warm"]
    if c["error"]:
        return [c["preset"], c["analysis"]] + ["—"] * 8 + [c["error"]]

    def pct(x):
        return f"{100 * c[x] / c['call_s']:.0f} %" if c["call_s"] > 0 else "—"

    other = c["call_s"] - c["all_s"]
    return [c["preset"], c["analysis"], f"{c['call_s']:.1f}", f"{w['call_s']:.1f}",
            pct("trace_s"), pct("lower_s"), pct("compile_s"),
            f"{100 * other / c['call_s']:.0f} %", f"{w['trace_s'] + w['lower_s']:.1f}",
            f"{w['compile_s']:.1f}", f"{c['programs']}",
            f"{w['cache_hits']}/{w['programs']}, {r['cache_kb']:.0f} KB"]


HEAD = ["preset", "analysis", "cold (s)", "warm (s)", "trace", "lower", "XLA", "other",
        "warm trace+lower (s)", "warm XLA/read (s)", "programs", "cache hits, size"]


def print_table(rows, markdown):
    body = [fmt_row(r) for r in rows]
    if markdown:
        print("| " + " | ".join(HEAD) + " |")
        print("|" + "|".join("---" for _ in HEAD) + "|")
        for b in body:
            print("| " + " | ".join(b) + " |")
        return
    width = [max(len(h), *(len(b[k]) for b in body)) for k, h in enumerate(HEAD)]
    print("  ".join(h.ljust(n) for h, n in zip(HEAD, width, strict=True)))
    for b in body:
        print("  ".join(x.ljust(n) for x, n in zip(b, width, strict=True)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", nargs="+", choices=PRESETS, default=None)
    ap.add_argument("--analysis", nargs="+", choices=ANALYSES, default=None)
    ap.add_argument("--quick", action="store_true",
                    help="hawkmoth and robobee; average, effectiveness and trim")
    ap.add_argument("--samples", type=int, default=128,
                    help="quadrature samples per wingbeat (default 128, the library's)")
    ap.add_argument("--cache-min-s", type=float, default=0.0,
                    help="cache programs compiling at least this long (default 0, as the CLI)")
    ap.add_argument("--markdown", action="store_true", help="print the table in Markdown")
    ap.add_argument("--json", type=str, default=None, metavar="FILE", help="also write the rows")
    ap.add_argument("--child", nargs=2, metavar=("PRESET", "ANALYSIS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(*args.child, args.samples)))
        return 0
    presets = args.preset or (QUICK["presets"] if args.quick else PRESETS)
    analyses = args.analysis or (QUICK["analyses"] if args.quick else ANALYSES)
    rows = []
    for p in presets:
        for a in analyses:
            r = measure(p, a, args.samples, args.cache_min_s)
            rows.append(r)
            c = r["cold"]
            print(f"# {p} {a}: cold {c['call_s']:.1f} s (process {c['process_s']:.1f} s, import "
                  f"{c['import_s']:.1f} s, preset {c['build_s']:.2f} s, prerequisites "
                  f"{c['prereq_s']:.1f} s)" + (f", warm {r['warm']['call_s']:.1f} s"
                                               if r["warm"] else f": {c['error']}"),
                  file=sys.stderr, flush=True)
    print(f"{args.samples}-sample rule; shares of the cold call; cache entries kept at "
          f"≥ {args.cache_min_s:g} s of compile")
    print_table(rows, args.markdown)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
