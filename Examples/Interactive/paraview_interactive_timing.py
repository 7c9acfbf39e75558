"""pvpython: still and interactive frames of the CT head in ParaView (docs/progressive.md).

Shows the CT head (scripts/fetch-data.sh) at 1024x768 once with the plugin's "Optical
Model Volume" representation and once with ParaView's stock "Volume" representation, in
the same run, with the transfer functions of Examples/Common/CTHeadScene.cxx, and times
frames rendered as the GUI renders them: StillRender (vtkPVRenderView sets the window's
desired update rate to 0.002 frames/s) and InteractiveRender (5 frames/s), the camera
turned 2 degrees before each frame. Prints the median of each kind and the ratios.

Usage (under xvfb-run; ParaView's VTK runs vtkSMPTools on one thread unless told):
  VTK_SMP_BACKEND_IN_USE=STDThread pvpython paraview_interactive_timing.py \
      --plugin build/lib/paraview-5.11/plugins/VolumeOpticsPlugin/VolumeOpticsPlugin.so \
      --data /work/data [--frames 7]
"""

import argparse
import os
import statistics
import time

from paraview.simple import (CreateView, GetColorTransferFunction,
                             GetOpacityTransferFunction, Hide, ImageReader,
                             LoadPlugin, Show)

COLOUR = [-1024, 0.00, 0.00, 0.00, -500, 0.55, 0.25, 0.15, -200, 0.88, 0.58, 0.45,
          200, 0.90, 0.66, 0.52, 400, 0.95, 0.90, 0.80, 1200, 1.00, 1.00, 0.92,
          3000, 1.00, 1.00, 1.00]
OPACITY = [-1024, 0.0, 0.5, 0.0, -500, 0.0, 0.5, 0.0, -350, 0.08, 0.5, 0.0,
           -150, 0.004, 0.5, 0.0, 200, 0.002, 0.5, 0.0, 400, 0.01, 0.5, 0.0,
           1200, 0.04, 0.5, 0.0, 3000, 0.08, 0.5, 0.0]
SPACING = [0.95703119999999997, 0.95703119999999997, 1.5]


def timed_frames(view, render, frames):
    times = []
    for _ in range(frames):
        view.GetActiveCamera().Azimuth(2.0)
        start = time.perf_counter()
        render()
        times.append(1000.0 * (time.perf_counter() - start))
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", required=True)
    parser.add_argument("--data", default=os.environ.get("VOLUMEOPTICS_DATA_DIR", "data"))
    parser.add_argument("--frames", type=int, default=7)
    args = parser.parse_args()
    LoadPlugin(args.plugin, remote=False, ns=globals())

    head = ImageReader(FileNames=[os.path.join(args.data, "ct-head", "matrix.dat")])
    head.DataScalarType = "short"
    head.DataByteOrder = "LittleEndian"
    head.DataExtent = [0, 255, 0, 255, 0, 107]
    head.DataSpacing = SPACING
    head.FileLowerLeft = 0

    view = CreateView("RenderView")
    view.ViewSize = [1024, 768]
    view.OrientationAxesVisibility = 0
    view.Background = [0, 0, 0]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    display = Show(head, view)
    display.ColorArrayName = ["POINTS", "ImageFile"]
    lut = GetColorTransferFunction("ImageFile")
    lut.RGBPoints = COLOUR
    lut.ScalarRangeInitialized = 1
    otf = GetOpacityTransferFunction("ImageFile")
    otf.Points = OPACITY
    otf.ScalarRangeInitialized = 1
    display.ScalarOpacityUnitDistance = 1.0

    camera = view.GetActiveCamera()
    centre = [0.5 * 255 * SPACING[0], 0.5 * 255 * SPACING[1], 0.5 * 107 * SPACING[2]]
    camera.SetFocalPoint(centre)
    camera.SetPosition(centre[0], centre[1] - 500.0, centre[2])
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)

    print("ParaView timing, 1024x768, load average %s, VTK_SMP_BACKEND_IN_USE=%s" %
          (open("/proc/loadavg").read().split()[:3], os.environ.get("VTK_SMP_BACKEND_IN_USE")))
    print("| representation | still ms | interactive ms | still / interactive |")
    print("|---|---|---|---|")
    results = {}
    for representation in ("Optical Model Volume", "Volume"):
        display.Representation = representation
        view.ResetCamera()
        view.SMProxy.StillRender()  # builds the mapper's volume and tables
        still = timed_frames(view, view.SMProxy.StillRender, args.frames)
        timed_frames(view, view.SMProxy.InteractiveRender, 3)  # lets the LOD estimate settle
        interactive = timed_frames(view, view.SMProxy.InteractiveRender, args.frames)
        results[representation] = (still, interactive)
        print("| %s | %.0f | %.0f | %.1fx |" % (representation, still, interactive,
                                                still / interactive))
    # ParaView's own cost of a frame: the same view with nothing shown.
    Hide(head, view)
    empty_still = timed_frames(view, view.SMProxy.StillRender, args.frames)
    empty_interactive = timed_frames(view, view.SMProxy.InteractiveRender, args.frames)
    print("| (nothing shown) | %.0f | %.0f | - |" % (empty_still, empty_interactive))
    ours = results["Optical Model Volume"][1]
    stock = results["Volume"][1]
    print("interactive: this representation / stock Volume = %.2f (<= 1 is as fast or faster)"
          % (ours / stock))


if __name__ == "__main__":
    main()
