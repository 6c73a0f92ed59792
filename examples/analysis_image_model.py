"""Image-driven model: a cell mask becomes the pattern, an actin image the motor field.

    python examples/analysis_image_model.py [--out DIR] [--mesh-size UM]

Uses synthetic images (a 1000 µm² disc mask at 0.5 µm/px and stripes at 30°) so it runs
anywhere; replace them with ``optocell.imagefiles.read_mask(...)`` / ``read_image(...)``.
Checks: the mask polygon has the disc's area, the orientation field finds the 30° of the
stripes, and the image-driven motor stores the energy of the uniaxial 30° motor within 2 %.
Writes ``energies.json`` into DIR.
"""

import argparse
import math
from pathlib import Path

from optocell import maskgeometry, orientation, patterns, pixelgrid
from optocell.io.jsoncsv import write_json
from optocell.analysis.samples import stripes_image
from optocell.motor import MotorField
from optocell.params import Model
from optocell.static import solve_static
from optocell.system import build_system

PIXEL_UM = 0.5


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("image_model_example"), metavar="DIR", help="output folder (default image_model_example)")
    ap.add_argument("--mesh-size", type=float, default=None, metavar="UM", help="FE mesh size [µm] (default 0.7)")
    a = ap.parse_args(argv)
    grid = pixelgrid.PixelGrid((161, 161), PIXEL_UM)  # image centre at (0, 0), y up
    X, Y = grid.pixel_centres()
    mask = X**2 + Y**2 <= 1000.0 / math.pi
    polys = maskgeometry.mask_to_polygons(mask, PIXEL_UM)  # [(N, 2) µm], largest first
    print(f"mask → {len(polys)} polygon(s), area {maskgeometry.polygon_area(polys[0]):.1f} µm², {len(polys[0])} vertices")
    assert abs(maskgeometry.polygon_area(polys[0]) / 1000.0 - 1) < 0.02
    pattern = patterns.from_polygons(polys, outline=polys[0], name="image disc")

    actin = stripes_image(mask.shape, 30.0, 12.0)  # fibres at 30° from +x
    field = orientation.orientation_field(actin, PIXEL_UM, sigma_px=2, mask=mask)
    print(f"orientation field: mean fibre angle {field.mean_angle_deg:.1f}°")
    assert abs(field.mean_angle_deg - 30.0) < 1.0, field.mean_angle_deg
    motor = MotorField("actin image", tensor_func=field)  # S n⊗n at the quadrature points

    model = Model()
    energies = {}
    for label, m in [("actin image", motor), ("uniaxial 30°", 30.0), ("isotropic", "isotropic")]:
        res = solve_static(build_system(pattern, model, m, mesh_size_um=a.mesh_size), 1.0)
        energies[label] = res.strain_energy_pJ
        print(f"{label:>14}: strain energy {res.strain_energy_pJ:.5f} pJ, total force {res.total_force_nN:.2f} nN at σ = 1 kPa")
    ratio = energies["actin image"] / energies["uniaxial 30°"]
    print(f"actin image / uniaxial 30°: {ratio:.4f}")
    assert abs(ratio - 1) < 0.02 and energies["isotropic"] > energies["uniaxial 30°"], energies
    write_json(a.out / "energies.json", {f"{k.replace(' ', '_')}_strain_energy_pJ": v for k, v in energies.items()})


if __name__ == "__main__":
    main()
