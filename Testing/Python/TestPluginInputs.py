"""pvpython test of the inputs the Volume representation takes beyond point scalars.

- cell data (the Wavelet through Point Data to Cell Data), coloured by the cell array:
  rendered (the mapper averages cells to points, as vtkCellDataToPointData);
- a 3-component point array coloured by its Magnitude, and by its component Y: the image
  equals that of a one-component array holding the same magnitude / component (made
  by a Calculator), to rounding (1 level);
- "Use Separate Opacity Array": not supported by this mapper; the view renders the colour
  array as without the setting (the representation warns, naming both arrays), not an
  empty view.

Usage: pvpython TestPluginInputs.py PLUGIN   (under xvfb-run)
"""

from paraview.simple import (Calculator, GetColorTransferFunction,
                             GetOpacityTransferFunction, Hide, LoadPlugin,
                             PointDatatoCellData, Show, Wavelet)

import plugin_testing as pt

SIZE = 64


def show(source, view, association, array, component=None, mode=None):
    display = Show(source, view)
    display.Representation = "Optical Model Volume"
    display.ColorArrayName = [association, array]
    lut = GetColorTransferFunction(array)
    pwf = GetOpacityTransferFunction(array)
    lut.RGBPoints = [0.0, 1.0, 0.3, 0.0, 300.0, 1.0, 1.0, 0.2]
    pwf.Points = [0.0, 0.0, 0.5, 0.0, 300.0, 0.15, 0.5, 0.0]
    if mode is not None:
        lut.VectorMode = mode
        lut.VectorComponent = component or 0
    display.LookupTable = lut
    display.ScalarOpacityFunction = pwf
    display.ScalarOpacityUnitDistance = 2.0
    return display


def lit_fraction(pixels):
    return (pixels.max(axis=2) > 8).mean()


def main():
    plugin = pt.plugin_path()
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(plugin, remote=False, ns=globals())
    view = pt.render_view(SIZE)
    wavelet = Wavelet()

    cells = PointDatatoCellData(Input=wavelet)
    display = show(cells, view, "CELLS", "RTData")
    pt.front_camera(view)
    image = pt.capture(view, "cells", SIZE)
    pt.check(lit_fraction(image) > 0.2, "cell data renders (%.0f%% of the view lit)"
             % (100 * lit_fraction(image)))
    Hide(cells, view)

    # A vector (RTData, 2 RTData, 0): magnitude sqrt(5) RTData, component Y 2 RTData.
    vectors = Calculator(Input=wavelet, ResultArrayName="V", Function="RTData*iHat+2*RTData*jHat")
    magnitude = Calculator(Input=wavelet, ResultArrayName="M", Function="sqrt(5)*RTData")
    component = Calculator(Input=wavelet, ResultArrayName="Y", Function="2*RTData")
    for what, vector_mode, index, reference in (("Magnitude", "Magnitude", 0, (magnitude, "M")),
                                                ("component Y", "Component", 1,
                                                 (component, "Y"))):
        display = show(vectors, view, "POINTS", "V", index, vector_mode)
        vector_image = pt.capture(view, "vector-" + vector_mode, SIZE)
        Hide(vectors, view)
        show(reference[0], view, "POINTS", reference[1])
        scalar_image = pt.capture(view, "scalar-" + vector_mode, SIZE)
        Hide(reference[0], view)
        diff = abs(vector_image - scalar_image).max()
        pt.check(lit_fraction(vector_image) > 0.2 and diff <= 1,
                 "vector array by %s renders as the scalar %s (max diff %d <= 1, %.0f%% lit)"
                 % (what, reference[1], diff, 100 * lit_fraction(vector_image)))

    # The opacity array is the reverse of the colour array: if it were used, the image
    # would change; the documented fallback takes the opacity from the colour array.
    reverse = Calculator(Input=wavelet, ResultArrayName="R", Function="300-RTData")
    display = show(reverse, view, "POINTS", "RTData")
    plain = pt.capture(view, "plain", SIZE)
    display.UseSeparateOpacityArray = 1
    display.OpacityArrayName = ["POINTS", "R"]
    separate = pt.capture(view, "separate-opacity", SIZE)
    pt.check(lit_fraction(separate) > 0.2 and abs(separate - plain).max() <= 1,
             "Use Separate Opacity Array: the colour array still renders (max diff %d)"
             % abs(separate - plain).max())
    pt.finish()


if __name__ == "__main__":
    main()
