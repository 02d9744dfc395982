"""The paper's Remark 3 design on the hydraulic cylinder (``symhyd design``, Figure 6).

* :mod:`~symhyd.paper.design.settings` -- the problem, objective and run settings (light: the
  CLI's parsers read their defaults there);
* :mod:`~symhyd.paper.design.problem` -- Step 1's constraints mapped into (D*, A*, P*) bounds,
  the physical design at θ*;
* :mod:`~symhyd.paper.design.free_response` -- the free-response overshoot objective;
* :mod:`~symhyd.paper.design.existence` -- numerical existence at the Step 1 optimum;
* :mod:`~symhyd.paper.design.search` -- Step 1: grid search and IPOPT refinement;
* :mod:`~symhyd.paper.design.closed_loop` -- Steps 2 and 3: the gain bound, the loop under a
  step force, the similarity check;
* :mod:`~symhyd.paper.design.workflow` -- Steps 1-3 as :func:`~symhyd.paper.design.workflow.run_design`;
* :mod:`~symhyd.paper.design.outputs` -- Figure 6, the Markdown report, the files.

These modules may name the cylinder. The map tools for any model (design regions,
tolerances, parameter boxes) stay in :mod:`symhyd.design`, which imports none of them.
"""
