"""Figures: the run's plots, their data and series, the figure worker, the 3-D animation."""
