"""A run's and an ensemble's scores: the paper's error metrics and NEES (metrics), the decimated
series (series), the ensemble consistency across Monte Carlo runs (consistency), the golden
numbers (golden). Pure computation: no files.
"""
