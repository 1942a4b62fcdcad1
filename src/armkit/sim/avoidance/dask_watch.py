"""A Dask worker plugin: every worker of a sweep's ``LocalCluster`` dies with its coordinator.

Imported only by the Dask engine (it imports ``distributed``).
"""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

from armkit.sim.avoidance.processes import die_with_parent


class ParentWatch(WorkerPlugin):
    """Run :func:`~armkit.sim.avoidance.processes.die_with_parent` in every worker.

    Dask registers a plugin again on each worker it starts later (a restarted worker is
    watched too).

    Parameters
    ----------
    parent : int
        The coordinator's process id.
    """

    name = "armkit-parent-watch"

    def __init__(self, parent: int):
        self.parent = parent

    def setup(self, worker) -> None:
        """Arm the watch in the worker's process."""
        die_with_parent(self.parent)
