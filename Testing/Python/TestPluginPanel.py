"""pvpython test of what the Properties panel shows for "Optical Model Volume".

1. Every property this plugin exposes (the "Optical Model" and "Scattering" groups of
   VolumeOpticsRepresentation.xml, read from the XML) is set through the display proxy,
   as the panel does, to a value other than its default; the test renders and reads the
   value back from the client-side vtkOpticalModelVolumeMapper (or its
   vtkVolumeProperty), so a property that does not reach what it documents fails, and a
   property exposed in the XML but missing from the table below fails.
2. The panel's visible set (panel_visibility.py applies pqProxyWidget's rules to the
   proxy's groups, levels and decorators) equals, for each optical model, this plugin's
   properties that act in that model (the table's `models`) plus the ParaView properties
   that act on any representation of the display or reach this representation through
   ParaView's property sharing (PARAVIEW_SHOWN, each checked to exist on the
   representation's own proxy or on the display); every other visible property is a
   surface-only one, and the test names it.
3. The other representation types (Surface, Volume, Slice, ...) show exactly what they
   show without the plugin (a child pvpython without it lists them): the groups the
   plugin re-declares to hide the surface settings keep ParaView's rules for them.

Usage: pvpython TestPluginPanel.py PLUGIN   (under xvfb-run; needs the `volumeoptics`
package on PYTHONPATH for the mapper's getters)
"""

import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

from paraview import servermanager
from paraview.simple import LoadPlugin, Render

import panel_visibility
import plugin_testing as pt

XML = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Plugin",
                   "VolumeOpticsPlugin", "VolumeOpticsRepresentation.xml")
ALL = set(range(7))  # every optical model, Auto (6) included
SCATTERING = {3, 4, 5, 6}  # the scattering models and Auto (which may plan one)
SHADED = {3, 4, 6}  # where Shade acts: single scattering (with shadows), Auto

SIZE = 64

# exposed name -> (value to set, check on (mapper, volume property) or None, the optical
# models in which the panel shows it). The cropping box is checked through the planes.
EXPECTED = {
    "OpticalModel": ("Emission Only", lambda m, p: m.GetOpticalModel() == 0, ALL),
    "SampleDistance": (0.25, lambda m, p: math.isclose(m.GetSampleDistance(), 0.25), ALL),
    "OpticalModelScalarOpacityUnitDistance":
        (3.5, lambda m, p: math.isclose(p.GetScalarOpacityUnitDistance(), 3.5), ALL),
    "OpticalModelBlendMode": ("Isosurface", lambda m, p: m.GetBlendMode() == 5, ALL),
    # Shown with the Volume representation's Blend Mode Isosurface / Slice (their hints).
    "OpticalModelIsosurfaceValues":
        ([150.0], lambda m, p: p.GetIsoSurfaceValues().GetNumberOfContours() == 1
         and math.isclose(p.GetIsoSurfaceValues().GetValue(0), 150.0), set()),
    "OpticalModelSliceFunction":
        ("Plane", lambda m, p: p.GetSliceFunction() is not None
         and p.GetSliceFunction().IsA("vtkPlane"), set()),
    "OpticalModelInterpolationType": ("Nearest", lambda m, p: p.GetInterpolationType() == 0,
                                      ALL),
    "Traversal": ("Cell Walk", lambda m, p: m.GetTraversal() == 2, ALL),
    "Quadrature": ("Trapezoid", lambda m, p: m.GetQuadrature() == 2, ALL),
    "CompositingOrder": ("Back to Front", lambda m, p: m.GetCompositingOrder() == 1, ALL),
    "EarlyTerminationError": (0.01, lambda m, p: math.isclose(m.GetEarlyTerminationError(),
                                                              0.01), ALL),
    "RegularStepTable": (0, lambda m, p: not m.GetRegularStepTable(), {1, 2, 6}),
    "TakePartInDepthPeeling": (0, lambda m, p: not m.GetTakePartInDepthPeeling(), ALL),
    "Jitter": (1, lambda m, p: m.GetJitter(), ALL),
    "JitterSeed": (7, lambda m, p: m.GetJitterSeed() == 7, set()),  # with Jitter on
    "TargetError": (0.01, lambda m, p: math.isclose(m.GetTargetError(), 0.01), {6}),
    "FullModel": (5, lambda m, p: m.GetFullModel() == 5, {6}),
    "SamplesPerPixel": (4, lambda m, p: m.GetSamplesPerPixel() == 4, SCATTERING),
    "Seed": (3, lambda m, p: m.GetSeed() == 3, SCATTERING),
    "ShadowMethod": (1, lambda m, p: m.GetShadowMethod() == 1, {4, 6}),
    "ProgressiveLevels": (2, lambda m, p: m.GetProgressiveLevels() == 2, ALL),
    "MaximumImageSampleDistance":
        (4.0, lambda m, p: math.isclose(m.GetMaximumImageSampleDistance(), 4.0), ALL),
    "AutoAdjustSampleDistances": (0, lambda m, p: not m.GetAutoAdjustSampleDistances(), ALL),
    "InteractiveSampleDistanceFactor":
        (4.0, lambda m, p: math.isclose(m.GetInteractiveSampleDistanceFactor(), 4.0), ALL),
    "OpticalModelUseCropping": (1, lambda m, p: m.GetCropping() == 1, ALL),
    "OpticalModelCroppingOrigin": ([1.0, 2.0, 3.0], None, ALL),
    "OpticalModelCroppingScale": ([2.0, 2.0, 2.0], None, ALL),
    "OpticalModelPlan": (None, None, {6}),  # read-only; its value: TestPluginPlan.py
    "ShowOpticalModelPlan": (None, None, {6}),  # a button; TestPluginPlan.py presses it
    "OpticalModelVolumeAnisotropy":
        (0.5, lambda m, p: math.isclose(p.GetScatteringAnisotropy(), 0.5), SCATTERING),
    "OpticalModelShade": (1, lambda m, p: p.GetShade() == 1, SHADED),
    # Shown with Shade on (set above, before these in the table's order).
    "OpticalModelAmbient": (0.3, lambda m, p: math.isclose(p.GetAmbient(), 0.3), set()),
    "OpticalModelDiffuse": (0.6, lambda m, p: math.isclose(p.GetDiffuse(), 0.6), set()),
    "OpticalModelSpecular": (0.4, lambda m, p: math.isclose(p.GetSpecular(), 0.4), set()),
    "OpticalModelSpecularPower":
        (20.0, lambda m, p: math.isclose(p.GetSpecularPower(), 20.0), set()),
}
SHADE_DEPENDENT = {"OpticalModelAmbient", "OpticalModelDiffuse", "OpticalModelSpecular",
                   "OpticalModelSpecularPower"}

# ParaView's own properties shown with "Optical Model Volume": why each acts.
PARAVIEW_SHOWN = {
    "Representation": "the representation type selector",
    "ColorArrayName": "the colour array (the Coloring group's editor, shared)",
    "AmbientColor": "part of the Coloring group's one editor widget (solid colour)",
    "DiffuseColor": "part of the Coloring group's one editor widget (solid colour)",
    "MapScalars": "Map Scalars off renders RGBA data directly (shared)",
    "Position": "the volume's transform (shared; the mapper reads the volume's matrix)",
    "Scale": "the volume's transform (shared)",
    "Orientation": "the volume's transform (shared)",
    "Origin": "the volume's transform (shared)",
    "Pickable": "whether the volume can be picked (shared)",
    "DataAxesGrid": "the data axes grid, drawn for any representation of the display",
    "PolarAxes": "the polar axes, drawn for any representation of the display",
}
# Drawn by the display itself (any type) or part of a group widget with a shared property.
DISPLAY_LEVEL = {"Representation", "DataAxesGrid", "PolarAxes", "AmbientColor",
                 "DiffuseColor"}
OTHER_TYPES = ["Outline", "Points", "Wireframe", "Surface", "Surface With Edges",
               "Volume", "Slice", "Feature Edges", "3D Glyphs", "Point Gaussian"]


def exposed_in_xml():
    """The display's property names this plugin's XML exposes from its representation."""
    root = ElementTree.parse(XML).getroot()
    names = set()
    for exposed in root.iter("ExposedProperties"):
        for prop in exposed.iter("Property"):
            names.add(prop.get("exposed_name") or prop.get("name"))
    return names


def representation_property_names():
    """Every property of the representation's own proxy (its own and the Volume
    representation's it inherits): what ShareProperties can reach."""
    pxm = servermanager.ProxyManager().SMProxyManager
    proxy = pxm.NewProxy("representations", "OpticalModelVolumeRepresentation")
    names = set()
    it = proxy.NewPropertyIterator()
    it.Begin()
    while not it.IsAtEnd():
        names.add(it.GetKey())
        it.Next()
    return names


def visible_for_types(display, types):
    found = {}
    for kind in types:
        display.Representation = kind
        found[kind] = sorted(panel_visibility.visible_properties(display.SMProxy))
    return found


def child_listing():
    """Run in a child pvpython without the plugin: the other types' visible sets."""
    from paraview.simple import CreateView, Show, Wavelet
    view = CreateView("RenderView")
    display = Show(Wavelet(), view)
    display.ColorArrayName = ["POINTS", "RTData"]  # as wavelet_scene colours it
    print("LISTING " + json.dumps(visible_for_types(display, OTHER_TYPES)), flush=True)
    os._exit(0)


def check_visible_sets(display):
    """Part 2: the visible set per optical model (see the docstring)."""
    own = representation_property_names()
    for name, why in PARAVIEW_SHOWN.items():
        pt.check(name in own or name in DISPLAY_LEVEL,
                 "%s (%s) reaches the representation or acts on the display" % (name, why))
    unknown = panel_visibility.unknown_decorators(display.SMProxy)
    pt.check(not unknown, "every shown property's decorators are understood (%s)" % unknown)
    display.Representation = "Optical Model Volume"
    for shade in (0, 1):
        display.OpticalModelShade = shade
        display.Jitter = 0
        for model in sorted(ALL):
            display.OpticalModel = model
            visible = set(panel_visibility.visible_properties(display.SMProxy))
            expected = {name for name, (_, _, models) in EXPECTED.items() if model in models}
            if shade and model in SHADED:
                expected |= SHADE_DEPENDENT
            expected |= set(PARAVIEW_SHOWN)
            surface_only = sorted(visible - expected - set(EXPECTED))
            pt.check(not surface_only, "model %d, Shade %d: no surface-only property is shown "
                     "(shown: %s)" % (model, shade, surface_only))
            pt.check(visible == expected,
                     "model %d, Shade %d: the panel shows exactly the acting properties "
                     "(missing %s, extra %s)" % (model, shade, sorted(expected - visible),
                                                 sorted(visible - expected)))
    display.Jitter = 1
    pt.check("JitterSeed" in panel_visibility.visible_properties(display.SMProxy),
             "Jitter Seed is shown with Jitter on")
    display.Jitter = 0


def check_other_types(display, plugin):
    """Part 3: the other representation types' panels are ParaView's own."""
    child = subprocess.run(
        [pt.paraview_executable("pvpython"), os.path.abspath(__file__), "--list-without-plugin"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=120)
    lines = [l for l in child.stdout.splitlines() if l.startswith("LISTING ")]
    pt.check(len(lines) == 1, "the child pvpython listed the panels without the plugin")
    if len(lines) != 1:
        print(child.stdout[-2000:])
        return
    without = json.loads(lines[0][len("LISTING "):])
    with_plugin = visible_for_types(display, OTHER_TYPES)
    for kind in OTHER_TYPES:
        pt.check(with_plugin[kind] == without[kind],
                 "%s: the panel is ParaView's own (added %s, removed %s)"
                 % (kind, sorted(set(with_plugin[kind]) - set(without[kind])),
                    sorted(set(without[kind]) - set(with_plugin[kind]))))
    display.Representation = "Optical Model Volume"


def main():
    if "--list-without-plugin" in sys.argv:
        child_listing()
    plugin = pt.plugin_path()
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(plugin, remote=False, ns=globals())
    import volumeoptics  # noqa: F401 (the wrapped mapper's getters)

    view = pt.render_view(SIZE)
    _, display = pt.wavelet_scene(view)
    Render(view)

    exposed = exposed_in_xml()
    pt.check(exposed == set(EXPECTED), "the XML exposes exactly the tested properties "
             "(untested %s, not exposed %s)" % (sorted(exposed - set(EXPECTED)),
                                                sorted(set(EXPECTED) - exposed)))
    grouped = set()
    for i in range(display.SMProxy.GetNumberOfPropertyGroups()):
        group = display.SMProxy.GetPropertyGroup(i)
        if group.GetXMLLabel() in ("Optical Model", "Scattering"):
            for j in range(group.GetNumberOfProperties()):
                grouped.add(display.SMProxy.GetPropertyName(group.GetProperty(j)))
    pt.check(grouped == set(EXPECTED), "the Optical Model and Scattering groups hold exactly "
             "the tested properties (missing %s, untested %s)"
             % (sorted(set(EXPECTED) - grouped), sorted(grouped - set(EXPECTED))))

    check_visible_sets(display)
    check_other_types(display, plugin)

    rep = display.GetClientSideObject().GetActiveRepresentation()
    mapper = rep.GetOpticalModelMapper() if hasattr(rep, "GetOpticalModelMapper") \
        else rep.GetActor().GetMapper()
    volume_property = rep.GetActor().GetProperty()
    for name, (value, holds, _) in EXPECTED.items():
        if value is None:
            continue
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
