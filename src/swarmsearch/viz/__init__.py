"""Figures: a run's (:mod:`.figures`), the vision demo's (:mod:`.vision`) and the sweep
report's (:mod:`.study_figures`). The only package that imports matplotlib (an
import-linter contract in ``pyproject.toml``)."""
