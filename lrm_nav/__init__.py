"""lrm_nav: layered risk mapping and risk-aware navigation for an autonomous powered wheelchair."""

__version__ = "0.1.0"
