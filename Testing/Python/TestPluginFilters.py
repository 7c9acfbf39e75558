"""pvpython test of the VolumeOptics filters of VolumeOpticsPlugin.

Applies Levoy Classifier and Levoy Shader (category "VolumeOptics") to a Wavelet, checks
that their outputs equal, value for value, what the module's own classes (imported from
the `volumeoptics` package) compute on the same image with the same settings, and
renders the shader's RGBA output with the "Optical Model Volume" representation
(Map Scalars off: pre-classified colour and opacity), which must light the view.

Usage: pvpython TestPluginFilters.py PLUGIN   (under xvfb-run; `volumeoptics` on
PYTHONPATH)
"""

from paraview import servermanager
from paraview.simple import (GetColorTransferFunction, LoadPlugin, Render, Show, Wavelet)
from vtkmodules.util.numpy_support import vtk_to_numpy

import plugin_testing as pt

SIZE = 64
CONTOUR = [150.0, 0.8, 1.5]  # value, opacity, thickness in world units


def main():
    plugin = pt.plugin_path()
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(plugin, remote=False, ns=globals())
    import volumeoptics

    wavelet = Wavelet()
    classifier = LevoyClassifier(Input=wavelet)  # noqa: F821 (defined by LoadPlugin)
    classifier.Scalars = ["POINTS", "RTData"]
    classifier.IsoValues = CONTOUR
    lut = GetColorTransferFunction("RTData")
    lut.RGBPoints = [37.35, 1.0, 0.3, 0.0, 276.83, 1.0, 1.0, 0.2]
    shader = LevoyShader(Input=classifier)  # noqa: F821
    shader.Scalars = ["POINTS", "RTData"]
    shader.ColorTransferFunction = lut
    shader.Specular = 0.4
    shader.UpdatePipeline()

    # The module's own classes on the same image.
    image = servermanager.Fetch(wavelet)
    own_classifier = volumeoptics.vtkLevoyClassifier()
    own_classifier.SetInputData(image)
    own_classifier.SetInputArrayToProcess(0, 0, 0, 0, "RTData")
    own_classifier.AddIsoValue(*CONTOUR)
    own_shader = volumeoptics.vtkLevoyShader()
    own_shader.SetInputConnection(own_classifier.GetOutputPort())
    own_shader.SetInputArrayToProcess(0, 0, 0, 0, "RTData")
    own_shader.SetColorTransferFunction(lut.GetClientSideObject())
    own_shader.SetSpecular(0.4)
    own_shader.Update()

    def array(data, name):
        values = data.GetPointData().GetArray(name)
        return None if values is None else vtk_to_numpy(values)

    plugin_opacity = array(servermanager.Fetch(classifier), "Opacity")
    own_opacity = array(own_classifier.GetOutput(), "Opacity")
    pt.check(plugin_opacity is not None and (plugin_opacity == own_opacity).all(),
             "Levoy Classifier's Opacity equals vtkLevoyClassifier's")
    pt.check(plugin_opacity is not None and plugin_opacity.max() > 0.5,
             "the contour at %g is classified (max opacity %.2f)"
             % (CONTOUR[0], plugin_opacity.max() if plugin_opacity is not None else -1))
    plugin_rgba = array(servermanager.Fetch(shader), "RGBA")
    own_rgba = array(own_shader.GetOutput(), "RGBA")
    pt.check(plugin_rgba is not None and plugin_rgba.shape == own_rgba.shape
             and (plugin_rgba == own_rgba).all(), "Levoy Shader's RGBA equals vtkLevoyShader's")

    view = pt.render_view(SIZE)
    display = Show(shader, view)
    display.Representation = "Optical Model Volume"
    display.ColorArrayName = ["POINTS", "RGBA"]
    display.MapScalars = 0
    pt.front_camera(view)
    Render(view)
    pixels = pt.capture(view, "levoy", SIZE)
    lit = (pixels.max(axis=2) > 8).mean()
    pt.check(lit > 0.1, "the shaded RGBA volume lights %.0f%% of the view (> 10%%)" % (100 * lit))
    pt.finish()


if __name__ == "__main__":
    main()
