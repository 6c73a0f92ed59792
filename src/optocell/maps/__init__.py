"""Traction maps (issue 18): the data class, measurements on maps and masks on the map grid.

Readers and writers are in :mod:`optocell.io.maps`; the substrate kernels (forward, FTTC) in
the core module :mod:`optocell.tfm`. Import order: ``maps`` may import ``io``, ``fit`` and
``specs``, never the reverse (tests/test_layout.py).
"""
