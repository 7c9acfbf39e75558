"""pvpython test of the VolumeOpticsPlugin ParaView plugin.

Loads the plugin, shows a Wavelet with the "Optical Model Volume" representation and,
for each optical model, checks that the setting reaches the vtkOpticalModelVolumeMapper
of the client-side representation and that the rendered image has the model's
signature:

- emission only, over black: the volume glows where it is, the corners stay black;
- absorption only, over white: the centre is darker than the background, and grey
  (absorption ignores the colour transfer function), the corners stay white;
- emission + absorption, over black: coloured light where the volume is; the same
  image (to 8-bit rounding) for both compositing orders and with early termination
  off; a halved sample distance takes more ray segments.

Usage: pvpython TestOpticalModelPlugin.py [PLUGIN]   (or VOLUMEOPTICS_PLUGIN=PLUGIN)
If the `volumeoptics` Python package (the wrapped VolumeOptics module) is importable,
the mapper's getters are read directly, and VOLUMEOPTICS_EXPECT_PYTHON=1 makes its
absence a failure; without it the settings are read from the mapper's PrintSelf text.
Set VOLUMEOPTICS_TEST_OUTPUT=DIR to keep screenshots.
Needs an X display (run under xvfb-run).
"""

import math
import os
import re
import shutil
import sys

from paraview.simple import CreateView, LoadPlugin, Render, Show, Wavelet

import plugin_testing
from plugin_testing import FAILURES, check, hold_x_connection

SIZE = 160


def plugin_path():
    path = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("VOLUMEOPTICS_PLUGIN", "")
    if not path or not os.path.isfile(path):
        sys.exit("TestOpticalModelPlugin: give the plugin file (argument or "
                 "VOLUMEOPTICS_PLUGIN), got %r" % path)
    return path


def import_wrapped_mapper():
    try:
        from volumeoptics import vtkOpticalModelVolumeMapper
    except ImportError as error:
        if os.environ.get("VOLUMEOPTICS_EXPECT_PYTHON") == "1":
            check(False, "import volumeoptics: %s" % error)
        else:
            print("note  volumeoptics not importable (%s): reading the mapper through"
                  " PrintSelf" % error)
        return None
    return vtkOpticalModelVolumeMapper


def capture(view, name):
    """Renders the view through SaveScreenshot; returns (height, width, 3) int pixels."""
    return plugin_testing.capture(view, name, SIZE)


def centre(pixels, half=4):
    h, w, _ = pixels.shape
    return pixels[h // 2 - half:h // 2 + half, w // 2 - half:w // 2 + half].reshape(-1, 3)


def corners(pixels, n=6):
    return [pixels[:n, :n], pixels[:n, -n:], pixels[-n:, :n], pixels[-n:, -n:]]


def main():
    path = plugin_path()
    x_connection = hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(path, remote=False, ns=globals())
    mapper_class = import_wrapped_mapper()

    wavelet = Wavelet()  # 21^3 points of RTData in [-10, 10]^3, values ~37..277

    view = CreateView("RenderView")
    view.ViewSize = [SIZE, SIZE]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0

    check("Optical Model Volume" in Show(wavelet, view).Representation.Available,
          "'Optical Model Volume' is a representation type of image data")
    # Orange-to-yellow colour, opacity rising with the data; the volume is translucent.
    _, display = plugin_testing.wavelet_scene(view, wavelet)

    view.ResetCamera()
    Render(view)

    rep = display.GetClientSideObject().GetActiveRepresentation()
    check(rep.GetClassName() == "vtkOpticalModelVolumeRepresentation",
          "client-side active representation is vtkOpticalModelVolumeRepresentation"
          " (got %s)" % rep.GetClassName())
    check(rep.IsA("vtkImageVolumeRepresentation"),
          "the representation is a vtkImageVolumeRepresentation")
    mapper = rep.GetActor().GetMapper()
    check(mapper is not None and mapper.GetClassName() == "vtkOpticalModelVolumeMapper",
          "the volume's mapper is a vtkOpticalModelVolumeMapper (got %s)"
          % (mapper.GetClassName() if mapper else None))
    if mapper_class is not None:
        check(isinstance(mapper, mapper_class), "wrapped mapper has its Python class")

    models = ["EmissionOnly", "AbsorptionOnly", "EmissionAbsorption"]
    orders = ["FrontToBack", "BackToFront"]

    def mapper_state():
        """(OpticalModel, CompositingOrder, SampleDistance, EarlyTerminationError)."""
        if mapper_class is not None:
            return (mapper.GetOpticalModel(), mapper.GetCompositingOrder(),
                    mapper.GetSampleDistance(), mapper.GetEarlyTerminationError())
        # Unwrapped, the mapper is a vtkVolumeMapper to Python; its PrintSelf is ours.
        fields = dict(re.findall(r"^\s*(OpticalModel|CompositingOrder|SampleDistance|"
                                 r"EarlyTerminationError): (\S+)$", str(mapper), re.M))
        return (models.index(fields["OpticalModel"]),
                orders.index(fields["CompositingOrder"]),
                float(fields["SampleDistance"]), float(fields["EarlyTerminationError"]))

    def last_samples():
        """Ray segments the mapper integrated in the last render."""
        if mapper_class is not None:
            return mapper.GetLastNumberOfSamples()
        return int(re.search(r"^\s*LastNumberOfSamples: (\d+)$", str(mapper), re.M).group(1))

    def check_mapper(model, order, distance, error, what):
        state = mapper_state()
        check(state[0] == model and state[1] == order
              and math.isclose(state[2], distance) and math.isclose(state[3], error),
              "%s: mapper (OpticalModel, CompositingOrder, SampleDistance, "
              "EarlyTerminationError) = %s, expected %s"
              % (what, state, (model, order, distance, error)))

    black, white = [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]

    # --- Emission only, over black -------------------------------------------------
    view.Background = black
    display.OpticalModel = "Emission Only"
    img = capture(view, "emission")
    check_mapper(0, 0, 0.5, 1e-3, "Emission Only")
    c = centre(img)
    check(c[:, 0].mean() > 40, "emission: centre glows (mean red %.1f > 40)" % c[:, 0].mean())
    check(all(k.max() <= 2 for k in corners(img)), "emission: corners stay black")

    # --- Absorption only, over white -----------------------------------------------
    view.Background = white
    display.OpticalModel = "Absorption Only"
    img = capture(view, "absorption")
    check_mapper(1, 0, 0.5, 1e-3, "Absorption Only")
    c = centre(img)
    check(c.max() < 250, "absorption: centre darker than the white background (max %d)"
          % c.max())
    spread = (c.max(axis=1) - c.min(axis=1)).max()
    check(spread <= 2, "absorption: centre is grey, colour TF ignored (max channel spread %d)"
          % spread)
    check(all(k.min() >= 253 for k in corners(img)), "absorption: corners stay white")

    # --- Emission + absorption, over black -----------------------------------------
    view.Background = black
    display.OpticalModel = "Emission and Absorption"
    img_ftb = capture(view, "emission_absorption")
    check_mapper(2, 0, 0.5, 1e-3, "Emission and Absorption")
    c = centre(img_ftb)
    check(c[:, 0].mean() > 20, "emission+absorption: centre lit (mean red %.1f)"
          % c[:, 0].mean())
    check((c[:, 0] > c[:, 2]).all(), "emission+absorption: centre has the TF's colour"
          " (red > blue)")
    check(all(k.max() <= 2 for k in corners(img_ftb)), "emission+absorption: corners black")

    samples_half = last_samples()

    display.CompositingOrder = "Back to Front"
    display.EarlyTerminationError = 0.0
    img_btf = capture(view, "emission_absorption_btf")
    check_mapper(2, 1, 0.5, 0.0, "Back to Front, no early termination")
    diff = abs(img_btf - img_ftb).max()
    check(diff <= 2, "front-to-back and back-to-front images agree (max diff %d)" % diff)

    display.CompositingOrder = "Front to Back"
    display.EarlyTerminationError = 1e-3
    display.SampleDistance = 1.0
    capture(view, "emission_absorption_d1")
    check_mapper(2, 0, 1.0, 1e-3, "SampleDistance 1")
    samples_one = last_samples()
    check(samples_one > 0 and samples_half > 1.5 * samples_one,
          "halving SampleDistance takes more ray segments (%d vs %d)"
          % (samples_half, samples_one))

    rep_text = str(rep)
    check("OpticalModelMapper:" in rep_text, "representation PrintSelf shows its mapper")

    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    try:
        main()
    finally:
        shutil.rmtree(plugin_testing.TEMP_DIR, ignore_errors=True)
