"""The numba kernels: pure functions on arrays, compiled once and cached.

Nothing here validates, allocates a scene or reads a file; :mod:`fdem.solver` builds the
arrays and calls :func:`fdem.kernels.step.advance`, which runs whole chunks of time
steps.

- :mod:`~fdem.kernels.columns`: the layout of every array the kernels share (the clock,
  the energies, the cohesive state and law, the platens, the contact pairs);
- :mod:`~fdem.kernels.triangle`: the co-rotational constant-strain triangle;
- :mod:`~fdem.kernels.cohesive`: the zero-thickness cohesive element and its law;
- :mod:`~fdem.kernels.platen`: the penalty contact of the nodes with the platens;
- :mod:`~fdem.kernels.overlap`: the geometry of a fragment-contact pair (the distance
  potential's overlap integral, the face integrals, a corner's depth);
- :mod:`~fdem.kernels.search`: the candidate pairs of fragment contact (a cell grid);
- :mod:`~fdem.kernels.fragment_contact`: the contact between fragments: forces, energy,
  handover and friction;
- :mod:`~fdem.kernels.step`: the step driver (central differences) and the energies.
"""
