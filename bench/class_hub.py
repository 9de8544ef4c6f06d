"""make bench-class: how many students a machine holds while they drag a figure's slider, through the class hub.

For N = 1, 2, 4, 8 concurrent students (each in their own single-user server and kernel, behind the hub's proxy),
every student drags the main control of a chapter's figure for a few seconds, the way JupyterLab does: a new value
at mouse rate (60 a second) but never more than one update in flight (ipywidgets waits for the kernel to be idle
before it sends the next value), each answered by a new JPEG frame in the viewport. Printed per N: frames per
second per student (median over students, and the 5th percentile over one-second windows of every student), CPU
milliseconds per frame (the kernels alone, and everything the hub runs: hub, proxy, servers, kernels), kernel
memory per student, and the capacity that follows: students per core at 15 frames per second while all drag, and
at a duty cycle (students drag a few seconds a minute). The last column is this script's own CPU (it stands for
the students' browsers; on a small machine it competes with the kernels). Prints, never asserts. Not run by `make bench` (its name
does not start with bench_) nor by CI.
"""
from __future__ import annotations

import argparse
import math
import pathlib
import statistics
import sys
import threading
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "deploy"))

import classhub  # noqa: E402
from common import table  # noqa: E402

TARGET_FPS = 15.0


def _cpu_seconds(procs) -> float:
    import psutil

    total = 0.0
    for p in procs:
        try:
            t = p.cpu_times()
            total += t.user + t.system
        except psutil.NoSuchProcess:
            pass
    return total


def _memory_mb(proc) -> tuple[float, float]:
    """(RSS, USS) of one process in MB: resident, and what only it holds (its own share of a class's RAM)."""
    m = proc.memory_full_info()
    return m.rss / 2 ** 20, m.uss / 2 ** 20


class Seat:
    """One student at their desk: server, kernel running the chapter, the figure found, its kernel process."""

    def __init__(self, hub: classhub.Hub, name: str, chapter: str):
        import psutil

        self.name = name
        self.student = hub.login(name)
        self.server = self.student.start_server()
        self.kernel = self.student.open_notebook(f"{classhub.COURSE_DIR}/{chapter}.ipynb")
        self.kernel.run_notebook(f"{classhub.COURSE_DIR}/{chapter}.ipynb")
        figures = [f for f in self.kernel.value(classhub.FIGURES)
                   if f["type"] in ("float", "int") and f["route"] in ("viewport", "image")]
        if not figures:
            raise RuntimeError(f"{chapter} shows no figure with a slider as its main control")
        self.figure = figures[0]
        self.pid = self.kernel.value("import os; _out = os.getpid()")
        self.proc = psutil.Process(self.pid)
        self.server_proc = self.proc.parent()
        lo, hi = self.figure["min"], self.figure["max"]
        step = self.figure.get("step") or (hi - lo) / 200
        ramp = [lo + k * step for k in range(int((hi - lo) / step) + 1)]
        self.path = ramp + ramp[-2:0:-1]                  # back and forth across the whole range
        if self.figure["type"] == "int":
            self.path = [int(round(v)) for v in self.path]
        self.at = 0
        self.frames: list[float] = []

    def drag(self, seconds: float, hz: float, start: float) -> None:
        """Move the slider for `seconds` from time `start`: one value per mouse event, one update in flight."""
        k, view = self.kernel, self.figure["view"]
        self.frames = []
        t_end = start + seconds
        tick = 1.0 / hz
        next_event = start
        while True:
            now = time.perf_counter()
            if now >= t_end:
                break
            if now < next_event:
                time.sleep(next_event - now)
            before = k.models[view]["updates"]
            self.at = (self.at + 1) % len(self.path)
            k.move(self.figure["control"], self.path[self.at])
            k.wait(lambda: k.models[view]["updates"] > before, 30, "frame")
            self.frames.append(time.perf_counter())
            next_event = max(next_event + tick, time.perf_counter() - tick)   # a late frame does not pile up events


def _window_fps(frames: list[float], start: float, seconds: float) -> list[int]:
    edges = np.arange(start, start + seconds - 1e-9, 1.0)
    counts = np.histogram(frames, bins=list(edges) + [start + seconds])[0] if len(edges) else []
    return [int(c) for c in counts[: max(int(seconds), 1)]]


def run(students: list[int], seconds: float, chapter: str, hz: float, threads: int, mem_limit: str,
        duty: float, warmup: float) -> None:
    import psutil

    n_max = max(students)
    names = [f"student{k + 1:02d}" for k in range(n_max)]
    t0 = time.perf_counter()
    with classhub.Hub(names, mem_limit=mem_limit, threads=threads) as hub:
        for name in names:                          # ask for every server first, as a class arriving does
            hub.login(name).hub_api("POST", f"/users/{name}/server")
        seats = [Seat(hub, name, chapter) for name in names]
        ready = time.perf_counter() - t0
        fig = seats[0].figure
        print(f"# {n_max} students ready in {ready:.0f} s (hub {hub.version}, chapter {chapter}, figure "
              f"{fig['title'] or '(untitled)'}: {fig['main']} in [{fig['min']}, {fig['max']}], frame "
              f"{fig['shape'][1]}x{fig['shape'][0]}); LP_NUM_THREADS={threads}, memory cap {mem_limit} a process, "
              f"{psutil.cpu_count()} cores; drag {seconds:g} s at up to {hz:g} events/s per student")
        idle_rss = {s.name: _memory_mb(s.proc) for s in seats}
        server_mem = statistics.median(_memory_mb(s.server_proc)[1] for s in seats)
        everything = hub.processes()
        cpu0 = _cpu_seconds(everything)
        time.sleep(5.0)                             # a class at rest: open notebooks, nobody dragging
        idle_ms = 1000 * (_cpu_seconds(everything) - cpu0) / 5.0 / n_max
        rows, summary = [], []
        for n in students:
            active = seats[:n]
            for s in active:                        # warm-up: the JPEG path and llvmpipe's variants compiled
                s.drag(warmup, hz, time.perf_counter())
            everything = hub.processes()
            kernels = [s.proc for s in active]
            me = psutil.Process()
            cpu0_all, cpu0_k, cpu0_me = _cpu_seconds(everything), _cpu_seconds(kernels), _cpu_seconds([me])
            rss0 = [_memory_mb(s.proc)[0] for s in active]
            start = time.perf_counter() + 0.2
            workers = [threading.Thread(target=s.drag, args=(seconds, hz, start)) for s in active]
            for w in workers:
                w.start()
            for w in workers:
                w.join()
            cpu_all = _cpu_seconds(everything) - cpu0_all
            cpu_k = _cpu_seconds(kernels) - cpu0_k
            cpu_me = _cpu_seconds([me]) - cpu0_me
            frames = sum(len(s.frames) for s in active)
            fps = [len(s.frames) / seconds for s in active]
            windows = [c for s in active for c in _window_fps(s.frames, start, seconds)]
            mem = [_memory_mb(s.proc) for s in active]
            growth = statistics.median(m[0] - r for m, r in zip(mem, rss0))
            ms_all = 1000 * cpu_all / max(frames, 1)
            ms_k = 1000 * cpu_k / max(frames, 1)
            per_core = 1000 / (TARGET_FPS * ms_all)
            rows.append((n, statistics.median(fps), float(np.percentile(windows, 5)) if windows else 0.0,
                         ms_k, ms_all, statistics.median(m[0] for m in mem), statistics.median(m[1] for m in mem),
                         growth, per_core, per_core / duty, 1000 * cpu_me / max(frames, 1)))
            summary.append((n, ms_all, statistics.median(m[1] for m in mem)))
        headers = ("students", "fps/student median", "fps p5 (1 s windows)", "CPU ms/frame kernels",
                   "CPU ms/frame all", "kernel RSS MB", "kernel USS MB", "RSS growth MB",
                   f"students/core @{TARGET_FPS:g} fps", f"students/core @{duty * 60:g} s/min",
                   "client CPU ms/frame")
        table(f"class hub: {chapter}, each student dragging {fig['main']} in their own kernel", rows, headers)
        _sizing(summary, server_mem, duty, idle_rss, idle_ms)


def busy_at_once(size: int, duty: float, quantile: float = 0.99) -> int:
    """How many of `size` students drag at the same moment, at most, `quantile` of the time (binomial)."""
    total = 0.0
    for k in range(size + 1):
        total += math.comb(size, k) * duty ** k * (1 - duty) ** (size - k)
        if total >= quantile:
            return k
    return size


def _sizing(summary, server_mem: float, duty: float, idle_rss: dict, idle_ms: float) -> None:
    """The advice: cores and memory for a few class sizes, from the busiest N measured."""
    n, ms_all, kernel_uss = summary[-1]
    per_student_mb = kernel_uss + server_mem
    print(f"\nsizing from N={n} (the most contended run): {ms_all:.1f} CPU ms a frame; {kernel_uss:.0f} MB kernel + "
          f"{server_mem:.0f} MB server (USS) a student; kernels at rest after the chapter: RSS median "
          f"{statistics.median(r for r, _ in idle_rss.values()):.0f} MB; a student at rest costs {idle_ms:.1f} CPU ms/s")
    print(f"cores: the students dragging at once 99% of the time (each drags {duty * 60:g} s a minute, "
          f"independently) at {TARGET_FPS:g} fps each, plus everyone's rest cost; memory: every student's "
          "kernel and server + 1 GB")
    for size in (30, 60, 120, 200):
        busy = busy_at_once(size, duty)
        cores = busy * TARGET_FPS * ms_all / 1000 + size * idle_ms / 1000
        cores_all = size * TARGET_FPS * ms_all / 1000
        gb = size * per_student_mb / 1024 + 1.0          # + 1 GB for the hub, the proxy and the system
        print(f"  a class of {size:3d}: {math.ceil(cores):3d} cores ({busy} dragging at once; "
              f"{math.ceil(cores_all)} if all drag together), {math.ceil(gb)} GB")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--students", type=int, nargs="+", default=[1, 2, 4, 8], help="class sizes N to measure")
    ap.add_argument("--seconds", type=float, default=10.0, help="drag time for each N")
    ap.add_argument("--warmup", type=float, default=1.0, help="drag time before each N's measurement")
    ap.add_argument("--chapter", default="00_introduction", help="the chapter whose first figure is dragged")
    ap.add_argument("--hz", type=float, default=60.0, help="mouse events a second while dragging")
    ap.add_argument("--threads", type=int, default=1, help="LP_NUM_THREADS for each student (GLFX_HUB_THREADS)")
    ap.add_argument("--mem-limit", default="2G", help="memory cap a process (GLFX_HUB_MEM_LIMIT)")
    ap.add_argument("--duty", type=float, default=5 / 60, help="share of the time a student drags (5 s a minute)")
    a = ap.parse_args(argv)
    if not a.students or min(a.students) < 1:
        raise ValueError(f"--students takes class sizes of 1 or more, got {a.students}")
    if not 0 < a.duty <= 1:
        raise ValueError(f"--duty is the share of time spent dragging, in (0, 1], got {a.duty}")
    if a.seconds <= 0 or a.hz <= 0:
        raise ValueError(f"--seconds and --hz must be positive, got {a.seconds} and {a.hz}")
    run(sorted(set(a.students)), a.seconds, a.chapter, a.hz, a.threads, a.mem_limit, a.duty, a.warmup)


if __name__ == "__main__":
    main()
