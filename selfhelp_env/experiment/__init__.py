"""``selfhelp reproduce``: the paper's experiment end to end (Sec. VI, Fig. 3-8), with paired
intervals over scenario seeds.

For each scenario seed (simulated worlds, or image folders with ``--repository``/``--route``) it
runs Algorithm 1 with the paper's policy (the ``k`` most novel images of each section, ``n``
samples each) and, from the same initial sampling set, the controls:

- ``random_set``: uniformly random repository sets of the evolved set's final size;
- ``random_queries``: Algorithm 1 with ``k`` random images of each section instead of the most
  novel ones (does introspection matter, or only retrieval?);
- ``whole_repository``: every repository image in the sampling set;

plus ``rise`` (final cycle minus cycle 1), and the secondary sweeps of the retrieval exponent tau
and of Wei & Croft's ``lam`` and ``mu``. It writes ``DIR/results.json`` (atomically), ``DIR/report.md``
and the figures (PNG).

Modules: :mod:`.runs` (one :func:`~.runs.run_variant` for every Algorithm 1 run, the controls),
:mod:`.analysis` (statistics; the evidence rule), :mod:`.reproduce` (the experiment over seeds and
the files), :mod:`.figdata` (figure data), :mod:`.report` (``report.md``), :mod:`.cli`.

``results.json`` keys (all metrics are fractions in [0, 1]; differences evolved minus control):

- ``command``: the exact command that wrote the file; ``preset``, ``seeds``, ``source``;
- ``headline_metric`` (``tolerant_average_precision``) and ``metrics``: the metric keys of
  ``LoopClosureMetrics.summary()`` tested (strict and ``tolerant_``: max precision, AP, recall at
  100 % and 99 % precision);
- ``claims[claim][metric]`` for claim in ``rise``, ``random_set``, ``random_queries``,
  ``whole_repository``: ``diff_mean`` (mean over seeds of the per-seed difference), ``ci_low`` /
  ``ci_high`` (95 % paired bootstrap interval, BCa; ``null`` with fewer than 3 seeds),
  ``per_seed`` (the differences in seed order), ``mc_error`` (Monte Carlo standard error of
  ``diff_mean`` from the finite random repeats; 0 for deterministic controls), ``verdict``
  (``holds`` / ``not shown`` / ``reversed``), ``method``, ``n_seeds``;
- ``random_repeats[control]``: ``repeats`` per seed, ``mc_below_third_of_half_width``, ``cap``;
- ``evidence``, ``interval``, ``claims_meaning``: the rules, in words;
- ``per_cycle``: means over seeds per cycle (``evolved``, ``evolved_sd``, ``random_set``,
  ``random_queries``, ``whole_repository``, ``sampling_set_size``), descriptive only;
- ``secondary``: one row per tau / lam / mu variant (``group``, ``label``, ``final``, ``cycle1``,
  ``sizes``, ``random_set[metric]`` with the claim keys above);
- ``per_seed``, ``config``, ``figure_data`` (``per_cycle_bands``: the per-cycle figure's data,
  the controls' paired intervals per cycle; ``seconds``: each figure step's), ``figures``,
  ``timings`` (``build[seed]`` with the scenario's phases, ``runs[seed]``, ``added_repeats``,
  ``figures``, ``total``), ``machine``.
"""

from selfhelp_env.experiment.cli import add_arguments, run
from selfhelp_env.experiment.reproduce import run_experiment

__all__ = ["add_arguments", "run", "run_experiment"]
