"""Traction maps (issue 18): measurements on maps, masks on the map grid, the layer-model map fit.

Readers and writers are in :mod:`optocell.io.maps`; the substrate kernels (forward, FTTC) in
the core module :mod:`optocell.tfm`. Import order: ``maps`` may import ``io``, ``fit`` and
``specs``, never the reverse (tests/test_layout.py). Import the names from their modules; the
package offers none of its own.
"""

__all__ = []
