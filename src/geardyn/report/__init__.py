"""Study reports: ``build_report(run_dir)`` writes report.md, a self-contained report.html
(figures embedded) and the claims table (claims.csv / .json / .md)."""

from .build import build_report

__all__ = ["build_report"]
