"""Image-driven model: a cell mask becomes the pattern, an actin image the motor field.

    python examples/analysis_image_model.py

Uses synthetic images (a 1000 µm² disc mask at 0.5 µm/px and stripes at 30°) so it runs
anywhere; replace them with ``optocell.imaging.read_mask(...)`` / ``read_image(...)``.
"""

import math

from optocell import imaging as im
from optocell import patterns
from optocell.analysis.samples import stripes_image
from optocell.motor import MotorField
from optocell.params import Model
from optocell.static import solve_static
from optocell.system import build_system

PIXEL_UM = 0.5


def main():
    grid = im.PixelGrid((161, 161), PIXEL_UM)  # image centre at (0, 0), y up
    X, Y = grid.pixel_centres()
    mask = X**2 + Y**2 <= 1000.0 / math.pi
    polys = im.mask_to_polygons(mask, PIXEL_UM)  # [(N, 2) µm], largest first
    print(f"mask → {len(polys)} polygon(s), area {im.polygon_area(polys[0]):.1f} µm², {len(polys[0])} vertices")
    pattern = patterns.from_polygons(polys, outline=polys[0], name="image disc")

    actin = stripes_image(mask.shape, 30.0, 12.0)  # fibres at 30° from +x
    field = im.orientation_field(actin, PIXEL_UM, sigma_px=2, mask=mask)
    print(f"orientation field: mean fibre angle {field.mean_angle_deg:.1f}°")
    motor = MotorField("actin image", tensor_func=field)  # S n⊗n at the quadrature points

    model = Model()
    for label, m in [("actin image", motor), ("uniaxial 30°", 30.0), ("isotropic", "isotropic")]:
        res = solve_static(build_system(pattern, model, m), 1.0)
        print(f"{label:>14}: strain energy {res.strain_energy_pJ:.5f} pJ, total force {res.total_force_nN:.2f} nN at σ = 1 kPa")


if __name__ == "__main__":
    main()
