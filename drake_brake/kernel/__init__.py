"""Compiled (numba) kernels of the safety path's hot loops, equivalent to the Python reference.

The Python implementations (dynamics.py, braking/, prediction/) stay the reference and the
fallback: every kernel here is tested against them, and a model or law a kernel does not cover
runs in Python. numba is imported only when a kernel is used.
"""
