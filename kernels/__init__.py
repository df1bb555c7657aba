"""Taichi kernels (installed as ``hybridloop.kernels``).

Kernels hold state in fields on ``@ti.data_oriented`` classes built from frozen configs;
orchestration stays in Python. Nothing here calls ``ti.init``: use
``hybridloop.core.runtime.init_taichi`` first.
"""
