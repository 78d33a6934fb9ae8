"""The campaign report: ``write_report(out, state)`` writes DIR/index.html with its figures
(``figures``: one function per figure), tables (``tables``: data, rendered by ``page``) and
the reading generated from the numbers (``reading``)."""

from .figures import PLOT_STRIDE, plot_columns
from .page import write_report
from .tables import flat_metrics

__all__ = ["PLOT_STRIDE", "flat_metrics", "plot_columns", "write_report"]
