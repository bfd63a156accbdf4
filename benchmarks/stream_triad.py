"""Memory bandwidth of this machine: the STREAM triad a[i] = b[i] + s c[i] (issue 7, roofline).

Compiled with numba (parallel loop, the same threading layer as the engine) at 1 and 2 threads over
arrays of `--mib` MiB each (far beyond the caches), best of `--repeat`; bandwidth counts 24 bytes per
element (two reads, one write; the write-allocate read is not counted, as in STREAM). A second
measurement over arrays that fit the L2 cache (`--cache-kib`, default 512 KiB each) gives the cache
bandwidth the kernels see when their data stay in cache.

    .venv/bin/python benchmarks/stream_triad.py
    .venv/bin/python benchmarks/stream_triad.py --json docs/results/benchmarks_issue7/stream.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402  (imports dembody first: it selects the threading layer)
import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba import njit, prange  # noqa: E402


@njit(parallel=True, cache=True)
def triad(a, b, c, s):
    """a = b + s c."""
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


def measure(n: int, threads: int, repeat: int, inner: int = 1) -> float:
    """Best triad bandwidth [B/s] over arrays of n doubles."""
    numba.set_num_threads(threads)
    a, b, c = np.zeros(n), np.random.default_rng(0).random(n), np.random.default_rng(1).random(n)
    triad(a, b, c, 3.0)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(inner):
            triad(a, b, c, 3.0)
        best = min(best, (time.perf_counter() - t0) / inner)
    return 24.0 * n / best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mib", type=int, default=256, help="MiB per array for the memory bandwidth (default 256)")
    ap.add_argument("--cache-kib", type=int, default=512, help="KiB per array for the cache bandwidth (default 512)")
    ap.add_argument("--repeat", type=int, default=10, help="tries, best kept (default 10)")
    ap.add_argument("--threads", type=lambda s: [int(v) for v in s.split(",")], default=[1, 2])
    ap.add_argument("--json", default=None, metavar="PATH", help="also write the results as JSON to PATH")
    args = ap.parse_args(argv)
    machine = harness.machine_info()
    out = {"benchmark": "stream_triad", "machine": machine, "bytes_per_element": 24, "memory": {}, "cache": {}}
    for line in harness.format_machine(machine):
        print(line)
    n_mem = args.mib * 2 ** 20 // 8
    n_cache = args.cache_kib * 2 ** 10 // 8
    for k in args.threads:
        mem = measure(n_mem, k, args.repeat)
        cache = measure(n_cache, k, args.repeat, inner=200)
        out["memory"][str(k)] = mem
        out["cache"][str(k)] = cache
        print(f"triad, {k} thread{'s' if k > 1 else ''}: memory {mem / 1e9:.1f} GB/s ({args.mib} MiB arrays), "
              f"cache {cache / 1e9:.1f} GB/s ({args.cache_kib} KiB arrays)")
    harness.write_report(out, args.json, print)
    return 0


if __name__ == "__main__":
    sys.exit(main())
