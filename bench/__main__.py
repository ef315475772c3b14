"""``python -m bench``: run every benchmark and print its figures."""

from __future__ import annotations

from . import (
    bench_analysis,
    bench_auth,
    bench_instructions,
    bench_load,
    bench_optimise,
    bench_optimise_jobs,
    bench_page,
    bench_report,
    bench_scene,
    bench_scene_fps,
    bench_server,
    bench_sweep,
    bench_sweeps_http,
)


def main() -> None:
    for mod in (bench_analysis, bench_sweep, bench_sweeps_http, bench_optimise, bench_optimise_jobs, bench_server,
                bench_report, bench_instructions, bench_scene, bench_scene_fps, bench_page, bench_auth, bench_load):
        print(f"== {mod.__name__} ==")
        mod.main()
        print()


if __name__ == "__main__":
    main()
