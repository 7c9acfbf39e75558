"""pvpython test: a volume with a translucent sphere, under ParaView's default depth
peeling (Depth Peeling and Depth Peeling For Volumes on).

The mapper takes part in the dual depth peeling of volumes (docs/paraview.md): the view
must show the nearer layer over the farther one. With C the volume's image over black, T
its transmittance (from its images over black and over white), S and Ts the same of the
sphere alone: C + T S for the sphere behind the volume, S + Ts C for the sphere in front
of it (before the mapper took part, the latter was shown as the former). Depth peeling for
volumes stays on in the view, and the mapper reports the peeling stages it took part in.
(TestMapperDepthPeeling checks a plane through the volume as well, in VTK.)

It also checks the view's FXAA (on by default): with only the volume shown, FXAA would
filter the bare background before the volume is drawn, so the representation turns it
off (no pixel changes, 30-70 ms a frame saved at 1024x768); with the sphere shown it is
on again (the sphere's edges are antialiased as without the volume). FXAA then filters
the peeled volume as well (as it does ParaView's own volumes), so the images compared are
taken with FXAA off.

Tolerance 4.5 levels per channel: the nearer layer, the farther one and the result are
rounded to 8 bits (0.5 each), the nearer layer's transmittance comes from two rounded
images (error <= 1/255, times the farther layer <= 1 level), and the peeling pass keeps
each of the two layers' blends in 8-bit textures (colour 0.5, alpha 0.5/255 times what
lies behind: 1 level a layer).

Usage: pvpython TestPluginTranslucent.py PLUGIN   (under xvfb-run)
"""

from paraview.simple import Hide, LoadPlugin, Show, Sphere

import plugin_testing as pt

SIZE = 96
TOLERANCE = 4.5


def main():
    plugin = pt.plugin_path()
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(plugin, remote=False, ns=globals())
    view = pt.render_view(SIZE)
    pt.check(view.DepthPeeling == 1 and view.DepthPeelingForVolumes == 1,
             "ParaView's defaults: depth peeling on, also for volumes")
    wavelet, volume = pt.wavelet_scene(view)
    pt.front_camera(view)
    C = pt.capture(view, "volume-black", SIZE)
    render_view = view.GetClientSideObject()  # this built-in session's vtkPVRenderView
    pt.check(view.UseFXAA == 1 and not render_view.GetUseFXAA(),
             "only the volume shown: FXAA (on in the view's settings) is off while it renders")
    view.Background = [1.0, 1.0, 1.0]
    W = pt.capture(view, "volume-white", SIZE)
    view.Background = [0.0, 0.0, 0.0]
    T = (W - C) / 255.0
    import volumeoptics  # noqa: F401 (the wrapped mapper)
    mapper = volume.GetClientSideObject().GetActiveRepresentation().GetActor().GetMapper()
    for where, z in (("behind", -16.0), ("in front of", 16.0)):
        # The sphere (z in [z - 5, z + 5]) lies wholly outside the volume's box [-10, 10]^3.
        sphere = Sphere(Radius=5.0, Center=[0.0, 0.0, z], ThetaResolution=32, PhiResolution=32)
        surface = Show(sphere, view)
        surface.ColorArrayName = ["POINTS", ""]
        surface.DiffuseColor = [0.2, 0.4, 1.0]
        surface.Opacity = 0.5
        both = pt.capture(view, "sphere-%s-volume-fxaa" % where.replace(" ", "-"), SIZE)
        pt.check(render_view.GetUseFXAA(), "sphere %s the volume: FXAA is on" % where)
        pt.check(render_view.GetRenderer().GetUseDepthPeelingForVolumes(),
                 "sphere %s the volume: depth peeling for volumes stays on" % where)
        pt.check(mapper.GetLastNumberOfPeelingStages() >= 2,
                 "sphere %s the volume: the mapper took part in %d peeling stages"
                 % (where, mapper.GetLastNumberOfPeelingStages()))
        # FXAA filters what the peeling composited, the volume too (as ParaView's own
        # volumes): the images compared are taken without it.
        view.UseFXAA = 0
        both = pt.capture(view, "sphere-%s-volume" % where.replace(" ", "-"), SIZE)
        Hide(wavelet, view)
        S = pt.capture(view, "sphere-alone-%d" % z, SIZE)
        view.Background = [1.0, 1.0, 1.0]
        Ts = (pt.capture(view, "sphere-alone-white-%d" % z, SIZE) - S) / 255.0
        view.Background = [0.0, 0.0, 0.0]
        Show(wavelet, view)
        view.UseFXAA = 1
        # The nearer layer over the farther one: (C, T) the volume, (S, Ts) the sphere.
        expected = C + T * S if where == "behind" else S + Ts * C
        diff = abs(both - expected).max()
        covered = (S.max(axis=2) > 8).mean()
        pt.check(covered > 0.02, "the sphere %s the volume covers %.0f%% of the view"
                 % (where, 100 * covered))
        pt.check(diff <= TOLERANCE, "sphere %s the volume: the view is the nearer over the "
                 "farther (max diff %.1f <= %.1f levels)" % (where, diff, TOLERANCE))
        Hide(sphere, view)
    pt.finish()


if __name__ == "__main__":
    main()
