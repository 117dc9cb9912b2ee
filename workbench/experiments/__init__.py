"""Experiments: typed options in, typed results out; comparisons, closed-loop runs, grids."""
