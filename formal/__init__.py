"""Formal proofs of the learner core with SymbiYosys from PyPI (YoWASP): ``make formal``,
``python -m formal [--quick] [--out build/formal] [--jobs N]``.

:mod:`formal.harness` holds the property harnesses, :mod:`formal.flow` the tasks, the
.sby files, the parallel runs and the summary. See docs/formal.md.
"""
