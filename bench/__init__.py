"""Benchmarks (`make bench`): medians of repeated runs, compile time apart, on one core."""
