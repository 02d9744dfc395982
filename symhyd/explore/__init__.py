"""``symhyd explore``: a local web app over the (D*, A*, P*) map, the experiment run at each click.

* :mod:`symhyd.explore.mapdata` -- the map: a sweep file, or the small grid computed on demand;
* :mod:`symhyd.explore.compute` -- one point's responses, "my cylinder", the target region;
* :mod:`symhyd.explore.forms` -- the page's form input, validated like the CLI's;
* :mod:`symhyd.explore.figures` -- the plotly figures;
* :mod:`symhyd.explore.app` -- the Dash layout and callbacks, and :func:`serve`.
"""
