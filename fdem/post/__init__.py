"""What is read from a run once it has been made: the crushing measures, the breakage
measures, the fields, the figures and the snapshot files.

- :mod:`~fdem.post.measures`: first major peak, strengths, fragments, cracks, fractal
  dimension (also the properties of :class:`fdem.Result`);
- :mod:`~fdem.post.breakage`: a result in the units of breakage models;
- :mod:`~fdem.post.fields`: the Cauchy stress of the triangles;
- :mod:`~fdem.post.plot`: the crack pattern and the force-displacement curve (matplotlib,
  imported when a figure is drawn);
- :mod:`~fdem.post.snapshots`: an XDMF time series for ParaView.
"""

from . import breakage, fields, measures, plot, snapshots

__all__ = ["breakage", "fields", "measures", "plot", "snapshots"]
