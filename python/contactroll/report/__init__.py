"""The HTML report of a result: summary, figures (PNG, also embedded), scenario table."""

from .html import REPORT, write_report

__all__ = ["REPORT", "write_report"]
