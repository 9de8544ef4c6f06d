"""Closing is clean (issue 27.4): a figure closed while another thread is inside set() says it was closed, and a
closed figure, still referenced (IPython's Out history keeps every figure a cell showed), holds none of what it
showed: its frames (the first PNG, the canvas widget), its HTML and layout widgets, its figure object's scene."""
import asyncio
import gc
import threading
import time
import weakref

import numpy as np
import pytest

from glfx import fog, intro, viewer


def test_closing_while_a_worker_is_inside_set_says_the_figure_was_closed():
    """The worker passed set()'s own check and handed its render to the OpenGL thread; the figure is closed before
    that thread takes it: the worker gets the "figure was closed" message (the old one: KeyError 'light_azimuth')."""
    box = {}

    async def main():
        fig = viewer.Figure(intro.IntroFigure(size=(32, 32)))

        def worker():
            try:
                fig.set(light_azimuth=40.0)
            except Exception as exc:  # the kind of error is what this test checks
                box["exc"] = exc

        t = threading.Thread(target=worker)
        t.start()
        time.sleep(0.5)            # the event loop is blocked: the worker's render waits in its queue
        fig.close()
        while t.is_alive():        # let the loop run the worker's render, on a closed figure
            await asyncio.sleep(0.01)
        t.join()
        return fig

    fig = asyncio.run(main())
    exc = box.get("exc")
    assert isinstance(exc, ValueError) and "figure was closed" in str(exc), repr(exc)
    assert fig.closed


@pytest.mark.parametrize("call", ["set", "refresh", "orbit", "render_direct"])
def test_every_call_on_a_closed_figure_says_so(call):
    fig = viewer.Figure(intro.IntroFigure(size=(16, 16)))
    fig.close()
    args = {"set": {"light_azimuth": 40.0}, "refresh": {}, "orbit": {"d_azimuth": 5.0}, "render_direct": {}}[call]
    with pytest.raises(ValueError, match="figure was closed"):
        getattr(fig, call)(**args)


def weakly(things: dict) -> dict:
    """{name: weak reference} of those that take one (an int or a tuple does not)."""
    refs = {}
    for k, v in things.items():
        try:
            refs[k] = weakref.ref(v)
        except TypeError:
            continue
    return refs


def held(fig) -> dict:
    """Weak references to what a figure shows and draws with, through its public attributes: the canvas (it holds
    the PNG frames), the figure's box, the status and caption HTML widgets, the controls' widgets and their layouts,
    the current frame, the figure object and what it made (its scene's objects: meshes, floors, lights, plots)."""
    import ipywidgets as W

    things = {"canvas": fig.view, "figure box": fig.widget, "status": fig.status, "caption": fig.caption,
              "figure object": fig.source, "frame": fig.frame}
    for name, w in fig.controls.items():
        things[f"control {name}"] = w
        things[f"layout of {name}"] = w.layout
    for i, box in enumerate(w for w in fig.widget.children if isinstance(w, W.Box)):
        things[f"layout of box {i}"] = box.layout
    for attr, v in vars(fig.source).items():
        parts = v.values() if isinstance(v, dict) else v if isinstance(v, (list, tuple)) else [v]
        for i, part in enumerate(parts):
            things[f"the figure object's {attr} {i}"] = part
    return weakly({k: v for k, v in things.items() if v is not None})


@pytest.mark.parametrize("make", [lambda: fog.FogFigure(size=(64, 64)), lambda: intro.IntroFigure(size=(64, 64))],
                         ids=["fog", "intro"])
def test_a_closed_figure_still_referenced_holds_nothing_it_showed(make):
    fig = viewer.Figure(make())
    refs = held(fig)
    assert {"canvas", "status", "figure object", "frame"} <= set(refs), sorted(refs)
    assert sum(k.startswith("the figure object's") for k in refs) >= 3, sorted(refs)
    fig.close()
    gc.collect()
    alive = sorted(k for k, r in refs.items() if r() is not None)
    assert not alive, f"a closed figure still holds: {alive}"
    assert fig.closed and "closed" in fig._repr_mimebundle_()["text/plain"]
