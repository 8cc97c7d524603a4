"""Benchmarks: planning runs over instance sets, and their summaries."""
