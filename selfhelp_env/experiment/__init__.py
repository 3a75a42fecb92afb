"""``selfhelp reproduce``: the paper's experiment end to end (Sec. VI, Fig. 3-8).

For each scenario seed ``S .. S+N-1`` it builds the :class:`~selfhelp_env.scenario.Scenario`,
runs Algorithm 1 with the paper's policy (the ``k`` most novel images of each section, ``n``
samples each) and, in the same run, the controls:

- ``random set``: a sampling set of the same size as the evolved one after each cycle, drawn
  uniformly from the repository (``--random-repeats`` draws, averaged);
- ``random queries``: Algorithm 1 with ``k`` random images of each section instead of the most
  novel ones (does introspection matter, or only retrieval?);
- ``whole repository``: every repository image in the sampling set.

It writes ``DIR/results.json`` (every number), ``DIR/report.md`` (tables of max precision and
average precision per cycle, sampling-set sizes, the controls, timings, the Fig. 7 theme table)
and the figures as PNG (Fig. 3-8 from the first seed, plus the metric-per-cycle summary over all
seeds).
"""


from selfhelp_env.experiment.cli import add_arguments, run
from selfhelp_env.experiment.reproduce import run_experiment

__all__ = ["add_arguments", "run", "run_experiment"]
