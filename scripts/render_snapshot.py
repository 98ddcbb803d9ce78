"""Render one ParaView snapshot of a silo run as PNG: a vertical slice through the axis,
particles coloured by species, silo walls translucent.

    xvfb-run -a -s "-screen 0 1280x1400x24 -noreset" pvpython scripts/render_snapshot.py RUN.pvd TIME_S OUT.png

TIME_S picks the snapshot nearest to that simulated time. The front half (y < 0) is cut away, so
the picture shows the bed's cross-section through the axis, where size segregation happens, not
its outer skin. ParaView's OpenGL window needs an X display; with Xvfb, -noreset keeps the
server up while ParaView opens its second connection.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from paraview.simple import (Clip, ColorBy, GetActiveViewOrCreate, GetColorTransferFunction, GetScalarBar,
                             OpenDataFile, Render, SaveScreenshot, Show, Text)


def snapshot_files(pvd_path, time_s):
    """The particle and wall files of the snapshot nearest time_s, and its time."""
    entries = [(float(d.get("timestep")), d.get("part"), d.get("file"))
               for d in ET.parse(pvd_path).getroot().iter("DataSet")]
    if not entries:
        raise SystemExit(f"{pvd_path}: no snapshots")
    nearest = min({t for t, _, _ in entries}, key=lambda t: abs(t - time_s))
    files = {part: f for t, part, f in entries if t == nearest}
    folder = Path(pvd_path).parent
    return folder / files["0"], folder / files["1"], nearest


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    pvd, time_s, out_png = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    particles_file, walls_file, t = snapshot_files(pvd, time_s)

    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [900, 1200]
    view.UseColorPaletteForBackground = 0
    view.Background = [1, 1, 1]
    view.OrientationAxesVisibility = 0

    particles = OpenDataFile(str(particles_file))
    slab = Clip(Input=particles, ClipType="Plane", Invert=0, Crinkleclip=1)  # keeps y >= 0, whole particles
    slab.ClipType.Normal = [0, 1, 0]
    slab.ClipType.Origin = [0, 0, 0]
    shown = Show(slab, view)
    shown.SetRepresentationType("Point Gaussian")
    # Each splat's radius is the particle's radius in metres: an identity scale function.
    r_min, r_max = particles.PointData["radius"].GetRange()
    shown.SetScaleArray = ["POINTS", "radius"]
    shown.ScaleTransferFunction.Points = [r_min, r_min, 0.5, 0.0, r_max, r_max, 0.5, 0.0]
    shown.ScaleByArray = 1
    shown.GaussianRadius = 1.0
    shown.ShaderPreset = "Sphere"
    ColorBy(shown, ("POINTS", "type"))
    colours = GetColorTransferFunction("type")
    colours.InterpretValuesAsCategories = 1
    colours.Annotations = ["0", "coarse", "1", "fines"]
    colours.IndexedColors = [0.80, 0.55, 0.20, 0.15, 0.35, 0.75]
    shown.SetScalarBarVisibility(view, True)
    bar = GetScalarBar(colours, view)
    bar.Title = "species"
    bar.TitleColor = bar.LabelColor = [0, 0, 0]

    walls = Show(OpenDataFile(str(walls_file)), view)
    ColorBy(walls, None)
    walls.AmbientColor = walls.DiffuseColor = [0.6, 0.6, 0.6]
    walls.Opacity = 0.15

    label = Show(Text(Text=f"t = {t:.2f} s (front half cut away)"), view)
    label.Color = [0, 0, 0]
    label.FontSize = 14

    view.ResetCamera()
    view.CameraPosition = [0, -1, 0]
    view.CameraFocalPoint = [0, 0, 0]
    view.CameraViewUp = [0, 0, 1]
    view.ResetCamera()
    Render(view)
    SaveScreenshot(out_png, view, ImageResolution=[900, 1200])


if __name__ == "__main__":
    main()
