"""The figure of docs/paraview.md's depth-peeling section: an "Optical Model Volume" with
a translucent sphere in front of it and a translucent plane through it, under ParaView's
default depth peeling, with the mapper taking part in the peeling (left) and with its
fallback (TakePartInDepthPeeling off: peeling for volumes turned off in the view, right).

Usage: xvfb-run -a pvpython docs/paraview/translucent_render.py PLUGIN OUT.png
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                "Testing", "Python"))

from paraview.simple import LoadPlugin, Plane, Render, SaveScreenshot, Show, Sphere  # noqa: E402

import plugin_testing as pt  # noqa: E402

SIZE = 360


def main():
    plugin, out = sys.argv[1], sys.argv[2]
    LoadPlugin(plugin, remote=False, ns=globals())
    view = pt.render_view(SIZE, background=(0.15, 0.15, 0.18))
    _, volume = pt.wavelet_scene(view)
    pt.front_camera(view)
    view.CameraPosition = [30.0, 25.0, 60.0]
    sphere = Sphere(Radius=5.0, Center=[2.0, 2.0, 14.0], ThetaResolution=48, PhiResolution=48)
    front = Show(sphere, view)
    front.ColorArrayName = ["POINTS", ""]
    front.DiffuseColor = [0.2, 0.5, 1.0]
    front.Opacity = 0.5
    plane = Plane(Origin=[-14.0, -14.0, 0.0], Point1=[14.0, -14.0, 0.0], Point2=[-14.0, 14.0, 0.0])
    through = Show(plane, view)
    through.ColorArrayName = ["POINTS", ""]
    through.DiffuseColor = [0.3, 1.0, 0.4]
    through.Opacity = 0.4
    images = []
    for take_part in (1, 0):
        volume.TakePartInDepthPeeling = take_part
        Render(view)
        name = out + (".peeled.png" if take_part else ".fallback.png")
        SaveScreenshot(name, view, ImageResolution=[SIZE, SIZE])
        images.append(name)
    # Side by side, with VTK's own image classes (no other Python packages needed).
    from vtkmodules.vtkIOImage import vtkPNGReader, vtkPNGWriter
    from vtkmodules.vtkFiltersCore import vtkImageAppend
    append = vtkImageAppend()
    append.SetAppendAxis(0)
    for name in images:
        reader = vtkPNGReader()
        reader.SetFileName(name)
        reader.Update()
        append.AddInputData(reader.GetOutput())
    append.Update()
    writer = vtkPNGWriter()
    writer.SetFileName(out)
    writer.SetInputData(append.GetOutput())
    writer.Write()
    for name in images:
        os.remove(name)


if __name__ == "__main__":
    main()
