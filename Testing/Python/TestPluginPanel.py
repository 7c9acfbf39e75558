"""pvpython test of the "Optical Model" panel group of VolumeOpticsPlugin.

Every property of the group is set through the display proxy, as the panel does, to a
value other than its default; the test renders and reads the value back from the
client-side vtkOpticalModelVolumeMapper (or its vtkVolumeProperty), so a property that
does not reach what it documents fails. It also checks that the group lists exactly the
properties below.

Usage: pvpython TestPluginPanel.py PLUGIN   (under xvfb-run; needs the `volumeoptics`
package on PYTHONPATH for the mapper's getters)
"""

import math

from paraview.simple import LoadPlugin, Render

import plugin_testing as pt

SIZE = 64

# exposed name -> (value to set, getter of the VTK object that must then hold it)
EXPECTED = {
    "OpticalModel": ("Emission Only", lambda m, p: m.GetOpticalModel() == 0),
    "SampleDistance": (0.25, lambda m, p: math.isclose(m.GetSampleDistance(), 0.25)),
    "OpticalModelScalarOpacityUnitDistance":
        (3.5, lambda m, p: math.isclose(p.GetScalarOpacityUnitDistance(), 3.5)),
    "OpticalModelBlendMode": ("Isosurface", lambda m, p: m.GetBlendMode() == 5),
    "OpticalModelIsosurfaceValues":
        ([150.0], lambda m, p: p.GetIsoSurfaceValues().GetNumberOfContours() == 1
         and math.isclose(p.GetIsoSurfaceValues().GetValue(0), 150.0)),
    "OpticalModelSliceFunction":
        ("Plane", lambda m, p: p.GetSliceFunction() is not None
         and p.GetSliceFunction().IsA("vtkPlane")),
    "OpticalModelInterpolationType": ("Nearest", lambda m, p: p.GetInterpolationType() == 0),
    "Traversal": ("Cell Walk", lambda m, p: m.GetTraversal() == 2),
    "Quadrature": ("Trapezoid", lambda m, p: m.GetQuadrature() == 2),
    "CompositingOrder": ("Back to Front", lambda m, p: m.GetCompositingOrder() == 1),
    "EarlyTerminationError": (0.01, lambda m, p: math.isclose(m.GetEarlyTerminationError(),
                                                              0.01)),
    "Jitter": (1, lambda m, p: m.GetJitter()),
    "JitterSeed": (7, lambda m, p: m.GetJitterSeed() == 7),
    "TargetError": (0.01, lambda m, p: math.isclose(m.GetTargetError(), 0.01)),
    "FullModel": (5, lambda m, p: m.GetFullModel() == 5),
    "SamplesPerPixel": (4, lambda m, p: m.GetSamplesPerPixel() == 4),
    "Seed": (3, lambda m, p: m.GetSeed() == 3),
    "ShadowMethod": (1, lambda m, p: m.GetShadowMethod() == 1),
    "ProgressiveLevels": (2, lambda m, p: m.GetProgressiveLevels() == 2),
    "MaximumImageSampleDistance":
        (4.0, lambda m, p: math.isclose(m.GetMaximumImageSampleDistance(), 4.0)),
    "AutoAdjustSampleDistances": (0, lambda m, p: not m.GetAutoAdjustSampleDistances()),
    "InteractiveSampleDistanceFactor":
        (4.0, lambda m, p: math.isclose(m.GetInteractiveSampleDistanceFactor(), 4.0)),
    "OpticalModelUseCropping": (1, lambda m, p: m.GetCropping() == 1),
    "OpticalModelCroppingOrigin": ([1.0, 2.0, 3.0], None),  # checked through the planes
    "OpticalModelCroppingScale": ([2.0, 2.0, 2.0], None),
}


def main():
    plugin = pt.plugin_path()
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(plugin, remote=False, ns=globals())
    import volumeoptics  # noqa: F401 (the wrapped mapper's getters)

    view = pt.render_view(SIZE)
    _, display = pt.wavelet_scene(view)
    Render(view)

    group = None
    for i in range(display.SMProxy.GetNumberOfPropertyGroups()):
        candidate = display.SMProxy.GetPropertyGroup(i)
        if candidate.GetXMLLabel() == "Optical Model":
            group = candidate
    pt.check(group is not None, "the display has an 'Optical Model' property group")
    names = set()
    if group is not None:
        for i in range(group.GetNumberOfProperties()):
            names.add(display.SMProxy.GetPropertyName(group.GetProperty(i)))
    pt.check(names == set(EXPECTED), "the group holds exactly the tested properties "
             "(missing %s, untested %s)" % (sorted(set(EXPECTED) - names),
                                            sorted(names - set(EXPECTED))))

    rep = display.GetClientSideObject().GetActiveRepresentation()
    mapper = rep.GetOpticalModelMapper() if hasattr(rep, "GetOpticalModelMapper") \
        else rep.GetActor().GetMapper()
    volume_property = rep.GetActor().GetProperty()
    for name, (value, holds) in EXPECTED.items():
        setattr(display, name, value)  # as a Python user (and the panel) sets it
        Render(view)
        if holds is not None:
            pt.check(holds(mapper, volume_property), "%s = %s reaches the mapper" % (name, value))
    # Cropping planes = origin + whole extent * scale (ParaView's definition).
    planes = mapper.GetCroppingRegionPlanes()
    expected = [1.0 + (-10) * 2.0, 1.0 + 10 * 2.0, 2.0 - 20.0, 2.0 + 20.0, 3.0 - 20.0, 3.0 + 20.0]
    pt.check(all(math.isclose(a, b) for a, b in zip(planes, expected)),
             "cropping origin and scale give the planes %s (expected %s)"
             % (list(planes), expected))
    pt.finish()


if __name__ == "__main__":
    main()
