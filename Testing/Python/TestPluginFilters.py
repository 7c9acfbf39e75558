"""pvpython test of the VolumeOptics filters of VolumeOpticsPlugin.

Applies Levoy Classifier and Levoy Shader (category "VolumeOptics") to a Wavelet, checks
that their outputs equal, value for value, what the module's own classes (imported from
the `volumeoptics` package) compute on the same image with the same settings, and
renders the shader's RGBA output with the "Optical Model Volume" representation
(Map Scalars off: pre-classified colour and opacity), which must light the view; and
runs the Optical Model Ray Caster with the view's camera, whose Radiance must be the
representation's image of the same scene.

Usage: pvpython TestPluginFilters.py PLUGIN   (under xvfb-run; `volumeoptics` on
PYTHONPATH)
"""

from paraview import servermanager
from paraview.simple import (GetColorTransferFunction, Hide, LoadPlugin, Render, Show,
                             Wavelet)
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
    Hide(shader, view)

    # The ray caster with the view's camera and the representation's transfer functions
    # gives the image the representation renders over black: Radiance's RGB rounded to
    # 8 bits (1 level). Both images have their pixel (0, 0) at the lower left.
    _, display = pt.wavelet_scene(view, wavelet)
    image = pt.capture(view, "representation", SIZE)
    caster = OpticalModelRayCaster(Input=wavelet)  # noqa: F821 (defined by LoadPlugin)
    caster.Scalars = ["POINTS", "RTData"]
    caster.ColorTransferFunction = display.LookupTable
    caster.ScalarOpacityFunction = display.ScalarOpacityFunction
    caster.ScalarOpacityUnitDistance = display.ScalarOpacityUnitDistance
    caster.InterpolationType = "Linear"
    caster.SampleDistance = display.SampleDistance
    caster.OutputSize = [SIZE, SIZE]
    caster.CameraPosition = view.CameraPosition
    caster.CameraFocalPoint = view.CameraFocalPoint
    caster.CameraViewUp = view.CameraViewUp
    caster.CameraViewAngle = view.CameraViewAngle
    output = servermanager.Fetch(caster)
    pt.check(output.GetDimensions()[:2] == (SIZE, SIZE), "the ray caster's image is %s"
             % (output.GetDimensions(),))
    radiance = array(output, "Radiance").reshape(SIZE, SIZE, 4)
    transmittance = array(output, "Transmittance").reshape(SIZE, SIZE)
    expected = (255 * radiance[:, :, :3].clip(0, 1) + 0.5).astype(int)
    diff = abs(expected - image).max()
    pt.check(diff <= 1, "Radiance equals the representation's image (max diff %d <= 1)" % diff)
    alpha_error = abs(1 - transmittance - radiance[:, :, 3]).max()
    pt.check(alpha_error < 1e-6, "Transmittance = 1 - Radiance alpha (max error %.2g)"
             % alpha_error)
    caster_display = Show(caster, view)
    caster_display.Representation = "Slice"
    pt.check(caster_display.Representation == "Slice", "the Radiance image shows as a Slice")
    pt.finish()


if __name__ == "__main__":
    main()
