"""Run a scene: chunks of explicit steps in numba, history, guards and stop checks in Python.

Notes
-----
A failure ends a chunk of steps when the scene has fragment contact; the solver then
rebuilds what the failure changed before the steps go on (:meth:`State.rebuild_contact`):

- the candidate pairs of fragment contact, with the clusters of nodes joined by intact
  elements: a pair sharing one corner whose fan has split between its triangles gets the
  offset of its potential (:mod:`fdem.kernels.fragment_contact`);
- platen contacts at both ends of each freed face, starting at the penetration they have
  (:mod:`fdem.kernels.platen`), and the stable step with their rows
  (:func:`fdem.timestep.time_step_of`): the step falls if the limit does;
- the pieces that have left the platens (wholly beyond their edges, clear of the others)
  are held at rest from then on, their kinetic energy a term of the balance
  (:meth:`State.eject`).

Every history sample records the fragments (their number, the pieces, the largest, the
median size), the step, its limit and limiting term; each element's failure time is kept,
so that the pieces at any sample can be rebuilt (:meth:`fdem.Result.fragments_at`). Once
the first major peak is found, samples follow ``history_points`` only.

Examples
--------
>>> import numpy as np
>>> import fdem
>>> theta = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
>>> disc = 1e-3 * np.column_stack([np.cos(theta), np.sin(theta)])
>>> result = fdem.crush(disc, mesh_size=5e-4, loading=fdem.Loading(speed=0.1),
...                     stop=fdem.Stop(strain=5e-4))
>>> result.stop_reason, result.energy_balance_error < 0.01
('displacement', True)

Modules: :mod:`~fdem.solver.state` (:class:`State`: the arrays a run mutates and what
happens to them between chunks of steps; public for the verification studies and
benchmarks that step the kernels beside the solver) and :mod:`~fdem.solver.driver`
(:func:`run`, :func:`crush`).
"""

from .driver import PEAK_IMBALANCE, crush, run

# the compile clock, for the tests of the progress report
from .driver import _CompileClock as _CompileClock  # noqa: E402
from .state import CLOSED_MARGIN, State

__all__ = ["CLOSED_MARGIN", "PEAK_IMBALANCE", "State", "crush", "run"]
