"""Input/output at the edges: atomic files and folder locks (:mod:`.atomic`), strict JSON and
CSV (:mod:`.jsoncsv`), managed output folders (:mod:`.outdir`), field files (:mod:`.fields`),
GeoJSON patterns (:mod:`.geojson`), traction-map files (:mod:`.maps`) and provenance
(:mod:`.provenance`). Import the names from their modules; the package offers none of its own.
"""

__all__ = []
