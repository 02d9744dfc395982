"""The paper's explorer: ``symhyd explore`` over the (D*, A*, P*) map of the cylinder.

* :mod:`symhyd.paper.explore.mapdata` -- the map: a sweep file, or the small grid computed on demand;
* :mod:`symhyd.paper.explore.compute` -- one point's responses, "my cylinder", the target region;
* :mod:`symhyd.paper.explore.forms` -- the page's form input, validated like the CLI's;
* :mod:`symhyd.paper.explore.figures` -- the plotly figures;
* :mod:`symhyd.paper.explore.app` -- the Dash layout and callbacks, and :func:`serve`.

These modules may name the cylinder. A generic sweep file of any model opens in the
generic explorer (:mod:`symhyd.explore.generic_app`), which imports none of them.
"""
