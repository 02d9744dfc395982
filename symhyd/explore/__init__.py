"""``symhyd explore``: a local web app over a sweep's map, the experiment run at each click.

The generic explorer, for any model's sweep file (``symhyd sweep --model M --axis ...``):

* :mod:`symhyd.explore.generic_view` -- the file's map and the experiment at a point;
* :mod:`symhyd.explore.generic_app` -- its Dash app and :func:`~symhyd.explore.generic_app.serve_generic`;
* :mod:`symhyd.explore.lock` -- the one experiment lock both explorers share.

The paper's D*A*P* explorer (the map of Section IV, "my cylinder", a target region) is the
paper's own code and lives in :mod:`symhyd.paper.explore`.
"""
