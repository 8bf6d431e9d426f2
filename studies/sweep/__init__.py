"""Sweeps: shape targets x particles per target x solver settings, every particle crushed.

A :class:`Sweep` is built in Python or read from a small TOML file (:func:`load_sweep`);
:func:`run_sweep` generates (or reuses) one particle library per target group, crushes
every particle with every solver setting (:func:`fdem.crush`) on local worker processes
or on a Dask cluster, and appends one row per case to ``results.csv`` in the output
folder, the case's result file (:meth:`fdem.Result.save`) in ``results/``.

Sweep file
----------
Every key is optional::

    n = 20                          # particles per group (default 20, as in the paper)
    tolerance = 0.05                # of the libraries (eq 25)
    reading = "moving_average"      # the outline r' of the roughness, eq 14
                                    # (shapes.ROUGHNESS_READINGS; this is the default)
    design = "middle"               # what Table 2 names mean: the baseline of the
                                    # indices a group does not vary (shapes.DESIGNS;
                                    # this is the default)
    groups = ["Rd=0.5", "Rd=0.9"]   # Table 2 names, or "table2" for all nine (the
                                    # default), or tables:
    # [[groups]]
    # name = "round"                # letters, digits and . _ = + -
    # EI = 0.75
    # Rd = 0.9
    # Rg = 0.002
    # seed = 7                      # default: shapes.seed_from_name(name)

    [solver]                        # the keywords of fdem.compression_scene besides
    material = "SANDSTONE"          # its items: material (by name, a constant of fdem),
    mesh_size = 1e-3                # mesh_size, cohesive, cohesive_factor,
                                    # elastic_zone, mesh_options

    [platens]                       # one table per item of a scene (fdem.scene.ITEMS:
    friction = [0.0, 0.5]           # platens, loading, contact, damping, numerics,
                                    # recording, stop), with the item's fields;
    [stop]                          # a list is a grid: every value is one setting
    strain = 0.05
    post_peak = 0.5

Lists of several keys expand as their product, in the order the keys are written. For a
field that is itself a list (``recording.outputs``, ``contact.edge_window``) a grid is a
list of lists; for ``mesh_options`` and ``loading.adaptive`` an array of tables. An item
table gives the item: the fields it lacks take the item's defaults (those of fdem.Stop
are no limit at all); an item without a table is the scene's default (the stop:
fdem.scene.DEFAULT_STOP). A flat option of the files before the items (``friction`` in
``[solver]``) is refused with its new place (``[platens] friction``); ``stop = {...}``
in ``[solver]`` still reads as the ``[stop]`` table.

Cases and their order
---------------------
Case ``Rd=0.7/s0/003`` is particle 3 of group ``Rd=0.7`` crushed with setting 0. Seeds
are explicit (each group's library seed, each particle's phase seed) and every worker
runs numba on one thread, so a row does not depend on the number of workers or on the
order in which cases finish; :func:`read_table` returns the rows sorted by case id.

Results table and resume
------------------------
``results.csv`` has the columns :func:`table_columns`: the inputs of the case (group,
targets, library seed and tolerance, particle index, phase seed, the particle's measured
indices, setting index and the value of every solver key the case ran with, defaults
included: ``solver.<keyword>`` for the builder's keywords and ``<item>.<field>`` for the
items' fields, :mod:`studies.sweep.options`), its measures
(:func:`measures`), ``error`` (``"<ExceptionType>: message"`` for a case that failed, the
measures then empty), ``result_file``, ``result_crc32`` (the CRC-32 of that file) and
``crc32``, the CRC-32 of the rest of the line.

Only the parent process writes to the output folder. A finished case's result file is
written to a temporary name, synced and renamed; then its row is appended as one line in
one ``write`` on a file opened for appending, and synced. A row is valid only if its line
ends with a newline and its checksum matches, so a line cut by a kill or a crash is never
read as a row: :func:`read_table` drops it, and a resumed sweep truncates it before
appending. A resumed sweep skips every case that has a row (a failed case included) and
runs the others; a case that was running when the sweep was killed had no row and runs
again, and so does a case whose result file is missing or fails its CRC-32 (its row is
dropped first). ``sweep.json`` records the sweep: resuming a folder with a different
sweep is refused, with what differs.

Before anything is written, :meth:`Sweep.validate` builds the scene of every solver
setting on a small stand-in disc, so a setting out of its range (a negative mesh size or
friction, say) is refused before any library is generated.

Modules: :mod:`~studies.sweep.options` (the solver keys, their kinds and defaults),
:mod:`~studies.sweep.definition` (:class:`Sweep`, its file), :mod:`~studies.sweep.table`
(``results.csv``), :mod:`~studies.sweep.worker` (one case; the backends) and
:mod:`~studies.sweep.run` (:func:`run_sweep`).
"""

# names beside the public surface (__all__) that the package's studies and tests read
from .definition import FORMAT as FORMAT
from .definition import VERSION as VERSION
from .definition import Case, Sweep, load_sweep, table2_sweep
from .options import MATERIALS as MATERIALS
from .options import SOLVER_DEFAULTS as SOLVER_DEFAULTS
from .options import SOLVER_OPTIONS as SOLVER_OPTIONS
from .options import canonical as canonical
from .options import crush_settings as crush_settings
from .run import DESCRIPTION as DESCRIPTION
from .run import LIBRARIES as LIBRARIES
from .run import RESULTS as RESULTS
from .run import SweepSummary, TextProgress, run_sweep, summary_by_group
from .table import TABLE as TABLE
from .table import TIMING_COLUMNS as TIMING_COLUMNS
from .table import crush_options, read_table, table_columns
from .worker import MEASURE_UNITS, measures
from .worker import RECORDED_ERRORS as RECORDED_ERRORS

__all__ = [
    "MEASURE_UNITS", "Case", "Sweep", "SweepSummary", "TextProgress", "crush_options", "load_sweep",
    "measures", "read_table", "run_sweep", "summary_by_group", "table2_sweep",
    "table_columns",
]

