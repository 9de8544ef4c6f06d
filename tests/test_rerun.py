"""Running a chapter top to bottom three times in one kernel (Run All, then twice more) must not pile up memory or
OpenGL objects: figures made again by the same cell close the old ones, and what they held is released.

Also a measuring tool: ``python tests/test_rerun.py [NOTEBOOK ...]`` prints the growth per chapter.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
CHAPTERS = sorted(p.name for p in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
MAX_GROWTH_MB = 30.0
PROBE = ("import gc as _gc, json as _json, psutil as _ps\n"
         "from glfx import gpu as _gpu\n"
         "_gc.collect()\n"
         "print('GLFX_PROBE', _json.dumps({'rss': _ps.Process().memory_info().rss, "
         "'gl': _gpu.live_objects() if hasattr(_gpu, 'live_objects') else {}}))")


class Kernel:
    """One real ipykernel, sent execute requests the way JupyterLab sends them (with the cell's id)."""

    def __init__(self, cwd: Path):
        import jupyter_client

        self.km, self.kc = jupyter_client.manager.start_new_kernel(kernel_name="python3", cwd=str(cwd))

    def run(self, code: str, cell_id: str | None = None, timeout: float = 300) -> str:
        content = {"code": code, "silent": False, "store_history": True, "user_expressions": {},
                   "allow_stdin": False, "stop_on_error": True}
        msg = self.kc.session.msg("execute_request", content, metadata={"cellId": cell_id} if cell_id else {})
        self.kc.shell_channel.send(msg)
        out = []
        while True:
            m = self.kc.get_iopub_msg(timeout=timeout)
            if m["parent_header"].get("msg_id") != msg["header"]["msg_id"]:
                continue
            kind = m["msg_type"]
            if kind == "stream":
                out.append(m["content"]["text"])
            elif kind == "error":
                raise AssertionError(f"cell {cell_id} failed: {m['content']['ename']}: {m['content']['evalue']}")
            elif kind == "status" and m["content"]["execution_state"] == "idle":
                return "".join(out)

    def probe(self) -> dict:
        line = next(ln for ln in self.run(PROBE).splitlines() if ln.startswith("GLFX_PROBE"))
        return json.loads(line.split(" ", 1)[1])

    def close(self):
        self.kc.stop_channels()
        self.km.shutdown_kernel(now=True)


def run_three_times(name: str) -> list[dict]:
    """The probe after each of three top-to-bottom runs of one chapter in one kernel."""
    nb = json.loads((NOTEBOOKS / name).read_text())
    cells = [(c.get("id"), "".join(c["source"])) for c in nb["cells"] if c["cell_type"] == "code"]
    k = Kernel(NOTEBOOKS)
    try:
        probes = []
        for _ in range(3):
            for cell_id, code in cells:
                k.run(code, cell_id)
            probes.append(k.probe())
        return probes
    finally:
        k.close()


@pytest.mark.parametrize("name", CHAPTERS)
def test_three_runs_in_one_kernel_do_not_pile_up_memory_or_gl_objects(name):
    first, _, third = run_three_times(name)
    growth = (third["rss"] - first["rss"]) / 2**20
    assert growth <= MAX_GROWTH_MB, f"{name}: the kernel grew by {growth:.1f} MB from the first run's end to the third's"
    assert first["gl"], "glfx.gpu.live_objects() reported nothing: the count cannot be checked"
    grown = {k: (first["gl"].get(k, 0), v) for k, v in third["gl"].items() if v > first["gl"].get(k, 0)}
    assert not grown, f"{name}: live OpenGL objects grew from the first run to the third (before, after): {grown}"


if __name__ == "__main__":
    for name in sys.argv[1:] or CHAPTERS:
        p = run_three_times(name)
        mb = [x["rss"] / 2**20 for x in p]
        print(f"{name:24s} rss after runs 1/2/3: {mb[0]:7.1f} {mb[1]:7.1f} {mb[2]:7.1f} MB  "
              f"growth 1->3: {mb[2] - mb[0]:+7.1f} MB  gl objects 1->3: {p[0]['gl']} -> {p[2]['gl']}")
