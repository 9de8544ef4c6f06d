"""Widget messages that arrive on another thread (JupyterLab 4.6 sends comms to a kernel subshell) must still
render on the GL thread, so the last frame always matches the last value."""
import asyncio
import threading

import numpy as np

from glfx import scene, viewer


def test_a_change_from_another_thread_renders_on_the_gl_thread():
    world, r = scene.demo_scene(detail=1), scene.Renderer((64, 64))
    seen = []

    def render(density, camera):
        seen.append(threading.current_thread())
        st = scene.RenderState(fog=scene.Fog("exp", color=(0.6, 0.6, 0.7), density=density))
        return r.render(world.everything, camera, world.lights, background=(0.6, 0.6, 0.7, 1), state=st)

    async def main():
        fig = viewer.Figure(render, [viewer.slider("density", 0.0, 1.0, 0.1)], camera=world.camera)
        first = fig.frame.copy()

        def student():  # what a subshell thread does with a slider message: set the trait
            for v in (0.3, 0.5, 0.9):
                fig.controls["density"].value = v

        t = threading.Thread(target=student)
        t.start()
        t.join()
        for _ in range(20):
            await asyncio.sleep(0.01)
        return fig, first

    fig, first = asyncio.run(main())
    assert all(th is threading.main_thread() for th in seen), "a frame was rendered off the GL thread"
    assert fig.values["density"] == 0.9
    assert not np.array_equal(fig.frame, first)
    assert np.array_equal(fig.frame, fig.render_direct(density=0.9))
