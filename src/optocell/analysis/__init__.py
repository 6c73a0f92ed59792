"""The Fig. S1 analyses of experimental data, one module each: :mod:`.decay` (displacement
decay length), :mod:`.energy` (per-cell energy, ANOVA), :mod:`.actin` (fibre order),
:mod:`.adhesion` (adhesion area), :mod:`.images` (image sets) and :mod:`.samples` (synthetic
sample data). Import the names from their modules; the package offers none of its own.
"""

__all__ = []
