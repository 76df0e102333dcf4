"""``swarmsearch report``: figures and a Markdown report from a sweep's ``results.csv``.

:func:`write_report` reads ``results.csv`` (one row per run, as the sweep writes it),
computes what the paper's Simulation Results section shows and what issue #5 adds,
and writes into the output folder (default ``<sweep>/report``), every file atomically:

=======================  ==============================================================
``report.md``            the report, with a "Claims" section stating for each of the
                         paper's claims whether this sweep shows it, and by which rule,
                         and a "Strategy claims" table of issue 15's (s1)-(s8)
``summary.json``         the same numbers, machine-readable (fits, optima, claims)
``bounds.csv``           every run's lower bound, efficiency and scale-free time
``mapping_time.png``     mapping time against speed, 95% bands, a line per aircraft
                         count, a panel per strategy (the paper's Figs. 11 and 13)
``fit.png``              per-speed means and the fitted quadratics
``optimum.png``          bootstrap distributions of the speed that minimises mapping time
``mission_time.png``     mission time and time to find the fugitive against speed
``separation.png``       closest approach per run against speed, and the commanded
                         separation (the paper's Fig. 14, summarised)
``comms.png``            communication volume, bytes/s, per aircraft count
``bounds.png``           each run's lower bound against its mapping time; efficiency
``scale_free.png``       mapping time and the scale-free time (units of a perfect sweep)
``baselines.png``        mapping time per strategy with the bound beside (several
                         strategies only)
``fugitive_speed.png``   the found fraction of a fugitive who moves against his speed
                         (runs with ``fugitive_moves`` only)
=======================  ==============================================================

A figure whose data the sweep does not hold (separation with one aircraft, baselines
with one strategy) is not drawn; the report says "not measured in this sweep".

The package, in the order the report is made:

:mod:`~swarmsearch.experiments.report.results`
    reading ``results.csv`` into :class:`Run` records (:class:`ReportError` for a bad table)
:mod:`~swarmsearch.experiments.report.stats`
    Student-t intervals, the quadratic fit, the bootstrap
:mod:`~swarmsearch.experiments.report.analysis`
    :class:`Analysis`: series, fits, lower bounds, the scale-free collapse
:mod:`~swarmsearch.experiments.report.claims`
    the paper's five claims, each judged by a stated rule
:mod:`~swarmsearch.experiments.report.strategy_claims`
    the strategy study's claims (s1)-(s8) (issue 15), each judged by a stated rule
:mod:`~swarmsearch.experiments.report.fugitive_claims`
    (s7) and the found fraction of a fugitive who moves against his speed
:mod:`~swarmsearch.experiments.report.markdown`
    ``report.md``, one function per section
:mod:`~swarmsearch.experiments.report.writer`
    :func:`write_report`: ``summary.json``, ``bounds.csv`` and the files above

The figures themselves are drawn by :mod:`swarmsearch.viz.study_figures` (the only
package that imports matplotlib is :mod:`swarmsearch.viz`).
"""

from swarmsearch.experiments.report.analysis import Analysis, Point, Series
from swarmsearch.experiments.report.claims import Claim, evaluate_claims
from swarmsearch.experiments.report.fugitive_claims import found_against_speed
from swarmsearch.experiments.report.results import (
    METRIC_COLUMNS,
    PARAMETER_COLUMNS,
    ReportError,
    Run,
    read_results,
)
from swarmsearch.experiments.report.stats import (
    CONFIDENCE,
    N_BOOT,
    Quadratic,
    bootstrap_quadratic,
    fit_quadratic,
    minimising_speed,
    t_interval,
)
from swarmsearch.experiments.report.strategy_claims import evaluate_strategy_claims
from swarmsearch.experiments.report.writer import FIGURES, write_report

__all__ = [
    "CONFIDENCE",
    "FIGURES",
    "METRIC_COLUMNS",
    "N_BOOT",
    "PARAMETER_COLUMNS",
    "Analysis",
    "Claim",
    "Point",
    "Quadratic",
    "ReportError",
    "Run",
    "Series",
    "bootstrap_quadratic",
    "evaluate_claims",
    "evaluate_strategy_claims",
    "fit_quadratic",
    "found_against_speed",
    "minimising_speed",
    "read_results",
    "t_interval",
    "write_report",
]
