"""instructions.pdf with real-part pictures beside today's simplified (box) pictures, in one run.

For the ``tractor-semitrailer`` preset, in this process:

1. First library load (printed, no target): index the LDraw library of ``LDRAWDIR``
   (:func:`pibrick.server.rendering.ldraw_library.configured_library`) and read every part the
   preset uses (one real-part render).
2. Cold render (target <= 3 s), box and real pictures side by side: a configuration whose
   content is new (the name changed each run), process warm (everything imported, one render of
   each kind done, the library index and its part meshes loaded). The real-part pictures of a
   design are cached (:mod:`pibrick.server.rendering.ldraw_pictures`), so a name change reuses
   them; the third figure empties those caches before each render (every picture drawn anew).
   The three kinds take turns, ``PIBRICK_BENCH_INSTRUCTIONS_RUNS`` (default 5) rounds, so a busy
   moment of the machine slows all three alike; each figure is the median wall time, with the
   median CPU time of the process beside it (on a machine shared with other work the wall time
   also counts the waits for a core).
3. Cached (target <= 20 ms): :func:`pibrick.server.artefacts.registry.render_artefact` with an
   in-memory store after one render that cached it (the cache key includes the library used):
   median of 50 fetches.

Without ``LDRAWDIR`` the real-picture figures print as n/a. Run: ``python -m bench.bench_instructions``.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time

__all__ = ["TARGET_CACHED_MS", "TARGET_COLD_S", "main"]

TARGET_COLD_S = 3.0
TARGET_CACHED_MS = 20.0


class _Store:
    def __init__(self) -> None:
        self.d: dict[str, tuple[str, bytes]] = {}

    def cache_get(self, key: str):
        return self.d.get(key)

    def cache_put(self, key: str, media_type: str, body: bytes) -> None:
        self.d[key] = (media_type, body)


def main() -> None:
    from pibrick.core.config.presets import preset_configuration
    from pibrick.server.artefacts import registry
    from pibrick.server.artefacts.renderers import build_docs as bd
    from pibrick.server.rendering import ldraw_library

    runs = int(os.environ.get("PIBRICK_BENCH_INSTRUCTIONS_RUNS", "5"))
    base = preset_configuration("tractor-semitrailer")

    pdf = bd.instructions_pdf  # what the instructions.pdf artefact renders, with the library given
    t = time.perf_counter()
    lib = ldraw_library.configured_library()
    if lib is not None:
        pdf(base, lib)
    first_load = time.perf_counter() - t
    pdf(base, None)
    n = 0

    def cold(lib_, fresh: bool = False) -> tuple[float, float]:
        nonlocal n
        n += 1
        c = dataclasses.replace(base, name=f"{base.name} {n}")
        if fresh:  # every picture drawn anew (the picture caches emptied first)
            from pibrick.server.rendering import ldraw_pictures

            ldraw_pictures._design_png.cache_clear()
            ldraw_pictures._parts_png.cache_clear()
        t0, c0 = time.perf_counter(), time.process_time()
        pdf(c, lib_)
        return time.perf_counter() - t0, time.process_time() - c0

    kinds = ["box"] + (["real", "fresh"] if lib is not None else [])
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in kinds}
    for _ in range(runs):  # the kinds take turns (module docstring)
        times["box"].append(cold(None))
        if lib is not None:
            times["real"].append(cold(lib))
            times["fresh"].append(cold(lib, fresh=True))

    def fig(kind: str) -> str:
        wall = statistics.median(w for w, _ in times[kind])
        cpu = statistics.median(c for _, c in times[kind])
        return f"{wall:.2f} s (CPU {cpu:.2f} s; median of {runs})"

    print(f"LDraw library: {'none (set LDRAWDIR)' if lib is None else lib.root} ({0 if lib is None else lib.file_count} files)")
    print(f"first library load + first real-part render: {first_load:.2f} s" if lib is not None else "first library load: n/a")
    print(f"cold instructions.pdf, box pictures:       {fig('box')}; target <= {TARGET_COLD_S:g} s")
    if lib is None:
        print("cold instructions.pdf, real-part pictures: n/a")
    else:
        print(f"cold instructions.pdf, real-part pictures: {fig('real')}; target <= {TARGET_COLD_S:g} s; "
              "new content, the designs' pictures cached")
        print(f"cold instructions.pdf, every real-part picture drawn anew: {fig('fresh')}")
    store = _Store()
    renderer = registry.registered_artefacts()["instructions.pdf"]
    registry.render_artefact(store, renderer, base)
    fetch_ms = []
    for _ in range(50):
        t0 = time.perf_counter()
        registry.render_artefact(store, renderer, base)
        fetch_ms.append((time.perf_counter() - t0) * 1000)
    print(f"cached instructions.pdf (in-process store): {statistics.median(fetch_ms):.2f} ms median (target <= {TARGET_CACHED_MS:g} ms)")


if __name__ == "__main__":
    main()
