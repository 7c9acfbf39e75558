"""Shared pieces of the plugin's pvpython / pvbatch tests.

check() records failures; finish() exits with their count. capture() renders a view
through SaveScreenshot and returns its pixels. wavelet_scene() builds the scene every
test renders: a Wavelet (21^3 points of RTData in [-10, 10]^3) shown with the
"Optical Model Volume" representation, an orange-to-yellow colour map and a translucent
opacity ramp.
"""

import ctypes
import os
import shutil
import socket
import sys
import tempfile
import time

from paraview.simple import (GetColorTransferFunction, GetOpacityTransferFunction, Render,
                             SaveScreenshot, Show, Wavelet)
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

FAILURES = []
TEMP_DIR = tempfile.mkdtemp(prefix="VolumeOpticsPluginTest-")

# The optical models as the panel names them, with the mapper's enum values.
MODELS = {"Emission Only": 0, "Absorption Only": 1, "Emission and Absorption": 2}
# The scattering models, lit by the view's lights (the panel's names and enum values).
SCATTERING_MODELS = {"Single Scattering": 3, "Single Scattering with Shadows": 4,
                     "Multiple Scattering": 5}


def background_for(model):
    """White behind absorption only (it darkens what is behind), black otherwise."""
    return [1.0, 1.0, 1.0] if model == "Absorption Only" else [0.0, 0.0, 0.0]


def check(condition, message):
    print(("ok    " if condition else "FAIL  ") + message, flush=True)
    if not condition:
        FAILURES.append(message)
    return condition


def finish():
    shutil.rmtree(TEMP_DIR, ignore_errors=True)
    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
    else:
        print("all checks passed")
    sys.stdout.flush()
    # os._exit: ParaView 5.11's interpreter teardown with views alive crashes now and then.
    os._exit(1 if FAILURES else 0)


def plugin_path(argv=None):
    argv = sys.argv if argv is None else argv
    path = argv[1] if len(argv) > 1 else os.environ.get("VOLUMEOPTICS_PLUGIN", "")
    if not path or not os.path.isfile(path):
        sys.exit("give the plugin file (argument or VOLUMEOPTICS_PLUGIN), got %r" % path)
    return os.path.abspath(path)


def hold_x_connection():
    """Keeps one X connection open for the whole test; returns it (or None).

    Xvfb resets when its last client disconnects (unless started with -noreset), and a
    connection attempted during the reset fails. ParaView opens and closes a probe window
    before the view's, so without this the view's window fails now and then.
    """
    if not os.environ.get("DISPLAY"):
        return None
    try:
        xlib = ctypes.CDLL("libX11.so.6")
    except OSError:
        return None
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    for _ in range(50):
        display = xlib.XOpenDisplay(None)
        if display:
            return display
        time.sleep(0.1)
    return None


def paraview_executable(name):
    """ParaView's program `name` (pvpython, pvbatch, pvserver) next to this interpreter,
    else the one on PATH."""
    exe = os.path.join(os.path.dirname(sys.executable), name)
    return exe if os.path.exists(exe) else (shutil.which(name) or name)


def free_port():
    """A TCP port nobody listens on now (the OS picks it)."""
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def read_png(filename):
    reader = vtkPNGReader()
    reader.SetFileName(filename)
    reader.Update()
    image = reader.GetOutput()
    width, height, _ = image.GetDimensions()
    pixels = vtk_to_numpy(image.GetPointData().GetScalars())
    return pixels.reshape(height, width, -1)[:, :, :3].astype(int)


def capture(view, name, size):
    """Renders `view` at size x size through SaveScreenshot; (size, size, 3) int pixels."""
    Render(view)
    out = os.environ.get("VOLUMEOPTICS_TEST_OUTPUT") or TEMP_DIR
    os.makedirs(out, exist_ok=True)
    filename = os.path.join(out, name + ".png")
    SaveScreenshot(filename, view, ImageResolution=[size, size], TransparentBackground=0)
    pixels = read_png(filename)
    check(pixels.shape[:2] == (size, size), "%s: screenshot is %dx%d"
          % (name, pixels.shape[1], pixels.shape[0]))
    return pixels


def wavelet_scene(view, source=None):
    """Shows `source` (default: a new Wavelet) in `view` as "Optical Model Volume".

    Returns (source, display).
    """
    source = source or Wavelet()
    lo, hi = 37.35310363769531, 276.8288269042969  # RTData's range on the default Wavelet
    display = Show(source, view)
    display.Representation = "Optical Model Volume"
    display.ColorArrayName = ["POINTS", "RTData"]
    lut = GetColorTransferFunction("RTData")
    lut.RGBPoints = [lo, 1.0, 0.3, 0.0, hi, 1.0, 1.0, 0.2]
    pwf = GetOpacityTransferFunction("RTData")
    pwf.Points = [lo, 0.0, 0.5, 0.0, hi, 0.15, 0.5, 0.0]
    display.LookupTable = lut
    display.ScalarOpacityFunction = pwf
    display.ScalarOpacityUnitDistance = 2.0
    display.SampleDistance = 0.5
    return source, display


def front_camera(view):
    """A perspective camera looking down -z at the whole volume (ParaView's reset camera).

    (A parallel projection set through the view's properties is not used by pvserver or
    by the ranks of pvbatch in ParaView 5.11: their images are perspective. The tests
    therefore compare perspective images.)
    """
    Render(view)  # paraview.simple resets the camera on a view's first render: do it now
    view.CameraPosition = [0.0, 0.0, 70.0]
    view.CameraFocalPoint = [0.0, 0.0, 0.0]
    view.CameraViewUp = [0.0, 1.0, 0.0]
    view.CameraViewAngle = 30.0
    view.CameraParallelProjection = 0


def exact_per_cell(display):
    """Cell Walk with Analytic quadrature: every cell is integrated exactly between the
    ray's entry and exit points on its faces. ParaView splits image data between ranks
    on cell faces, so a rank integrates exactly the cells 1 rank integrates on its part
    of the ray, whatever the camera: images differ only by rounding.
    """
    display.Traversal = "Cell Walk"
    display.Quadrature = "Analytic"


def render_view(size, background=(0.0, 0.0, 0.0)):
    from paraview.simple import CreateView
    view = CreateView("RenderView")
    view.ViewSize = [size, size]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = list(background)
    return view
