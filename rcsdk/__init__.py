"""rcsdk: support below the four layers, importable by every one of them (docs/architecture.md).

``jitcache`` chooses the numba cache folder of the compiled kernels, ``jitnotice`` tells the
user while they compile. Neither imports anything of the project.
"""
