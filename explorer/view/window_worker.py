"""The explorer window's worker side: results computed in a thread, swapped in on the event loop.

A part of :class:`~explorer.view.window.ExplorerWindow` (a mixin). A change of F, G,
the order, the timing or a motion starts a :class:`~explorer.recompute.Recompute` job in
a worker thread (a newer change cancels the older job); a repeating timer on the
window's event loop (:meth:`WorkerSide.poll`) shows the job's progress in the status
line and the selected joint's view as soon as the worker has aligned that joint (it
does so first), and once the job is done installs its results and shows them in short
steps (the translated skeleton, the alignment view, each trajectory plot, the singular
values), so that no step blocks the loop for long; while playing, the ticks alternate
between a frame and a step. Off screen, :meth:`WorkerSide.wait` does the
same at once.
"""

from __future__ import annotations

import threading
import time

__all__ = ["WorkerSide", "TIMER_MS"]

TIMER_MS = 15
"""Period of the window's timer (playback, the worker's progress and results), in milliseconds."""


class WorkerSide:
    """The worker thread, the timer and the status line of :class:`~explorer.view.window.ExplorerWindow`."""

    def _ensure_timer(self) -> None:
        """A repeating timer on the window's event loop calling :meth:`poll` (once; none off screen)."""
        iren = self.plotter.iren
        if self._timer_id is not None or iren is None:
            return
        iren.add_observer("TimerEvent", lambda *_: self.poll())
        self._timer_id = iren.create_timer(TIMER_MS, repeating=True)

    def poll(self) -> None:
        """The timer's work: changes made on other threads, the playback's next frame, the worker's
        progress, its results when ready."""
        self._apply_pending()
        clock = self._clock
        if self.playing and clock is not None:
            frame = clock.frame_at(time.monotonic())
            if frame != self.session.params.frame:
                self._turn = not self._turn
                if self._swap is not None and self._turn:  # a swap step and a frame: one per tick, in turn
                    self._swap_step()
                    return
                self._update(frame=frame)
            if not clock.playing:  # the end, without looping
                self.playing = False
        if self._swap is not None:  # results being swapped in: one short step per tick
            self._swap_step()
            return
        job = self._job
        if job is None:
            return
        if job.joint_alignment is not None and not self._joint_shown:  # the selected joint's, first
            self._joint_shown = True
            if job.install_joint() and not self.session.is_cached("alignment"):
                self._swap = self._view_in()
                self._swap_step()
            return
        if not job.done:
            text = f"{job.progress}..." if job.progress else "computing..."
            if text != self.status:
                self._show_status(text)
            return
        self._job = self._worker = None
        self._show_status("")
        if job.install():
            self._swap = self._swap_in()
        elif job.error is not None:
            self.show_message(f"translation failed: {job.error}")
            self._mark_stale(False)

    _turn = False
    """Playing while results are swapped in: the ticks alternate between a frame and a step."""

    def _swap_step(self) -> None:
        if next(self._swap, StopIteration) is StopIteration:
            self._swap = None

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the worker's results and swap them in (off screen, scripts, tests); False on timeout."""
        self._apply_pending()  # a change made on another thread starts its job now
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.busy:  # the selected joint's view, the results, their steps
            worker = self._worker
            if worker is not None and worker.is_alive() and self._swap is None:
                step = None if self._joint_shown else 0.05  # the joint's view as soon as it is ready
                left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
                worker.join(step if left is None else left if step is None else min(step, left))
                if deadline is not None and time.monotonic() >= deadline and worker.is_alive():
                    return False
            self.poll()  # a newer change queued meanwhile starts its own job here
        return True

    def _on_change_anywhere(self, change) -> None:
        """The session's observer: a change made on the window's thread is shown at once, one made
        on another thread (a script's) is queued for the event loop's next tick (:meth:`poll`), as
        VTK and matplotlib must be driven from the window's thread."""
        if threading.get_ident() == self._owner:
            self._on_change(change)
            return
        with self._pending_lock:
            self._pending.append(change)

    def _apply_pending(self) -> None:
        with self._pending_lock:
            pending, self._pending = self._pending, []
        for change in pending:
            self._on_change(change)

    def _view_in(self):
        """Show the selected joint's view (its alignment installed) in short steps; render once."""
        yield from self.view_steps(self.session.joint_alignment(), fast=True)
        self._render_plots()

    def _swap_in(self):
        """Show installed results in short steps: the translated skeleton, then the plots."""
        with self._one_render():
            self._show_translated()
            self._sync_sliders()
        yield
        for _ in self.update_steps():
            if self._pushed:  # steps that only measure or draw into a layer show nothing new
                self._render_plots()
            yield
        self._mark_stale(False)
        self._render_plots()

    def _render_plots(self) -> None:
        """Render the plots' side only (the scene keeps its last image)."""
        if self.figure is None:
            self.render()
            return
        scene = self.plotter.renderers[0]
        scene.DrawOff()
        try:
            self.render()
        finally:
            scene.DrawOn()
        self._pushed = False

    @property
    def busy(self) -> bool:
        """True while a worker computes results or they are being swapped in."""
        return self._job is not None or self._swap is not None

    def _start_recompute(self) -> None:
        """Cancel the running job; compute the missing stages in a worker thread."""
        if self._job is not None:
            self._job.cancel()
        self._swap = None
        job = self.session.recompute()
        if not job.needed:
            self._job = self._worker = None
            self._show_status("")
            self._show_results()
            return
        self._job, self._joint_shown = job, False
        self._worker = threading.Thread(target=job.run, name="explorer-recompute", daemon=True)
        self._worker.start()
        self._mark_stale(True)
        self._show_status("computing...")
        self._ensure_timer()

    def _render_scene(self) -> None:
        """Render the scene's side only (scene and controls; the plots keep their last image)."""
        if self.figure is None:
            self.render()
            return
        plots = self.plotter.renderers[self.plotter.renderers.loc_to_index((0, 1))]
        plots.DrawOff()
        try:
            self.render()
        finally:
            plots.DrawOn()

    def _show_status(self, text: str) -> None:
        self.status = text
        self._status_actor.SetInput(text)
        if not self.plotter.suppress_rendering:
            self._render_scene()

    def _mark_stale(self, stale: bool) -> None:
        if self._stale_actor is not None:
            self._stale_actor.SetInput("stale: updating the plots..." if stale else "")
