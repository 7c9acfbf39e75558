"""Sort-last parallel test of VolumeOpticsPlugin: 2 and 3 ranks render what 1 rank does.

Driver (pvpython): TestPluginParallel.py PLUGIN
  runs `mpiexec -n K pvbatch TestPluginParallel.py PLUGIN --render DIR` for K = 1, 2, 3
  and compares the images of every optical model with the 1-rank ones.
Renderer (pvbatch, every rank): renders the Wavelet scene of plugin_testing with each
  optical model into DIR/<model>.png.

ParaView splits the Wavelet between ranks along z on cell faces; each rank ray casts
its piece, and IceT composites the pieces front to back with the over operator on
premultiplied 8-bit RGBA. The mapper walks cells with analytic quadrature, so each rank
integrates exactly the cells 1 rank integrates on its part of every ray
(plugin_testing.exact_per_cell).

Emission only is rendered twice: dim (a 4x larger Scalar Opacity Unit Distance, a
quarter of the light, no channel at 255) and bright (EMISSION_BRIGHT: the unit distance of
the other models, so that the light of the pieces sums past 255; the test checks that
more than 1% of the 1-rank pixels saturate). IceT's 8-bit over operator adds the pieces'
light without saturating: rendered per piece, the bright case wrapped around (measured:
max diff 255 levels at 2 ranks, 33 of 9216 pixels dark where 1 rank renders > 200).
With several ranks emission only is therefore gathered and rendered by rank 0 like the
scattering models below (GATHERED, tolerance 1 level: see there).

Tolerance, in 8-bit levels per channel, for K ranks:
- each rank's image is rounded to 8 bits before compositing (<= 0.5 each), IceT rounds
  each of its K - 1 over operations (<= 0.5 each), the 1-rank image is rounded once
  (<= 0.5): K/2 + (K-1)/2 + 1/2 = K levels;
- a pixel with light and an alpha below one 8-bit level is sent with alpha = 1/255
  (vtkOpticalModelVolumeMapper::SortLastCompositing: IceT drops alpha-0 pixels), so the
  light of every piece behind it is scaled by 1 - 1/255 instead of 1: the light behind a
  piece is <= 1, and with 3 ranks two pieces can be in front of the last one: up to
  K - 1 levels more.
Total 2K - 1: 3 levels for 2 ranks, 5 for 3. The test also checks that the images are
not empty (so black-on-black cannot pass) and reports the largest difference measured.
Single scattering without shadows depends on the view ray's samples only, like
emission-absorption: the pieces are rendered separately, with the same bound. (It walks
equidistant samples on the eye-anchored lattice, which the ranks share; the one segment
a piece's face cuts is integrated as two parts, a quadrature difference this bound does
not cover: measured 1-2 levels.)

Single scattering with shadows and multiple scattering (MULTIPLE_SCATTERING_SAMPLES paths
per pixel, seed MULTIPLE_SCATTERING_SEED) need the medium between a sample and the light
and along scattered paths, which crosses the pieces' faces: with several ranks rank 0
gathers the whole volume and renders it, the others render nothing
(vtkOpticalModelVolumeRepresentation::RequestData). Rank 0's float image is then the
1-rank one (same data, camera and lights; multiple scattering's paths depend on the seed
and the pixel, not on the threads), and compositing it with the other ranks' empty
pixels is exact; the background is black (no light of its own, so the sort-last alpha of
1/255 adds nothing) and the background blend happens once, in 8 bits, on both sides: the
images differ only by the 8-bit rounding of the final blend, tolerance 1 level. The same
holds for multiple scattering of the Wavelet's values as cell data (CELL_DATA: the
gather merges the pieces' cells).

Multiple scattering is also rendered with a grey background (ENVIRONMENT), its
environment light: the ranks render over black and the view adds the background after
compositing, so the mapper takes the view's background as its environment
(vtkOpticalModelVolumeMapper::SetCompositedBackground; without it the images differed by
204 levels). The 1-rank pixel is round(C + (1 - A) b); the K-rank one
round(round(C) + (1 - round(A)) b) with A raised to 1/255 where it is lower and there is
light: 0.5 (C) + 0.5 b (A, b <= 0.4) + b (the raised alpha) + 0.5 + 0.5 (the two final
roundings) = 2.1 levels, tolerance 2.

Rendering the pieces separately instead (the shadows end at a piece's faces) differed from 1 rank
by up to 8 levels (shadows, 3 ranks) and 226 (multiple scattering), measured with
the gather disabled (docs/paraview.md), so the test can fail.
"""

import os
import shutil
import subprocess
import sys
import tempfile

import plugin_testing as pt

SIZE = 96
MULTIPLE_SCATTERING_SAMPLES = 4
MULTIPLE_SCATTERING_SEED = 7
SCATTERING_UNIT_DISTANCE = 0.25
LIT_BY_ENVIRONMENT = "Multiple Scattering, grey environment"
ENVIRONMENT = [0.4, 0.4, 0.4]
CELL_DATA = "Multiple Scattering, cell data"
EMISSION_BRIGHT = "Emission Only, bright"
GATHERED = ("Emission Only", EMISSION_BRIGHT, "Single Scattering with Shadows",
            "Multiple Scattering", LIT_BY_ENVIRONMENT, CELL_DATA)


ALL_MODELS = list(pt.MODELS) + [EMISSION_BRIGHT] + list(pt.SCATTERING_MODELS) + [
    LIT_BY_ENVIRONMENT, CELL_DATA]


def render(plugin, out):
    from paraview.simple import LoadPlugin
    LoadPlugin(plugin, remote=False, ns=globals())
    view = pt.render_view(SIZE)
    wavelet, display = pt.wavelet_scene(view)
    pt.exact_per_cell(display)
    pt.front_camera(view)
    for model in pt.MODELS:
        display.OpticalModel = model
        view.Background = pt.background_for(model)
        display.ScalarOpacityUnitDistance = 8.0 if model == "Emission Only" else 2.0
        pt.capture(view, model.replace(" ", ""), SIZE)
    display.OpticalModel = "Emission Only"  # as bright as the other models: saturates
    view.Background = pt.background_for("Emission Only")
    pt.capture(view, image_name(EMISSION_BRIGHT)[:-len(".png")], SIZE)
    # A denser medium than above: the shadows, which cross the pieces' faces, are deep.
    display.ScalarOpacityUnitDistance = SCATTERING_UNIT_DISTANCE
    display.SamplesPerPixel = MULTIPLE_SCATTERING_SAMPLES
    display.Seed = MULTIPLE_SCATTERING_SEED
    view.Background = [0.0, 0.0, 0.0]
    display.Traversal = "Equidistant"  # what the scattering models integrate with
    display.Quadrature = "Midpoint"
    for model in pt.SCATTERING_MODELS:
        display.OpticalModel = model
        pt.capture(view, model.replace(" ", ""), SIZE)
    # The background is multiple scattering's environment light, also where the view
    # renders the ranks' images over black and adds the background after compositing.
    view.Background = ENVIRONMENT
    pt.capture(view, LIT_BY_ENVIRONMENT.replace(" ", ""), SIZE)
    # Cell data: the gathered volume merges the pieces' cells too.
    from paraview.simple import Hide, PointDatatoCellData
    Hide(wavelet, view)
    cells = PointDatatoCellData(Input=wavelet)
    _, cell_display = pt.wavelet_scene(view, cells)
    cell_display.ColorArrayName = ["CELLS", "RTData"]
    for name in ("ScalarOpacityUnitDistance", "SamplesPerPixel", "Seed", "Traversal",
                 "Quadrature"):
        cell_display.SetPropertyWithName(name, display.GetPropertyValue(name))
    cell_display.OpticalModel = "Multiple Scattering"
    view.Background = [0.0, 0.0, 0.0]
    pt.capture(view, CELL_DATA.replace(" ", ""), SIZE)


def image_name(model):
    return model.replace(" ", "") + ".png"


def run_ranks(plugin, ranks, out):
    pvbatch = pt.paraview_executable("pvbatch")
    mpiexec = os.environ.get("MPIEXEC", "mpiexec")
    command = [mpiexec, "--allow-run-as-root", "--oversubscribe", "-n", str(ranks), pvbatch,
               os.path.abspath(__file__), plugin, "--render", out]
    # pvpython runs as an MPI singleton: its OMPI_/PMIX_ variables would make mpiexec
    # think it is nested in a job.
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    env["VOLUMEOPTICS_TEST_OUTPUT"] = out
    result = subprocess.run(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, timeout=240)
    if result.returncode != 0:
        print(result.stdout[-3000:])
    pt.check(result.returncode == 0, "mpiexec -n %d pvbatch exits with 0 (got %d)"
             % (ranks, result.returncode))


def main():
    if "--render" in sys.argv:
        # No sys.exit() here: pvbatch crashes when a script exits with views alive.
        render(sys.argv[1], sys.argv[sys.argv.index("--render") + 1])
        return
    plugin = pt.plugin_path()
    root = tempfile.mkdtemp(prefix="TestPluginParallel-")
    keep = os.environ.get("VOLUMEOPTICS_TEST_OUTPUT")
    try:
        images = {}
        for ranks in (1, 2, 3):
            out = os.path.join(keep or root, "ranks%d" % ranks)
            os.makedirs(out, exist_ok=True)
            run_ranks(plugin, ranks, out)
            images[ranks] = {m: pt.read_png(os.path.join(out, image_name(m)))
                             for m in ALL_MODELS
                             if os.path.exists(os.path.join(out, image_name(m)))}
        for model in ALL_MODELS:
            one = images[1].get(model)
            if not pt.check(one is not None, "%s: 1-rank image written" % model):
                continue
            background = [255 * c for c in (ENVIRONMENT if model == LIT_BY_ENVIRONMENT
                                            else pt.background_for(model))]
            lit = (abs(one - background).max(axis=2) > 8).mean()
            pt.check(lit > 0.2, "%s, 1 rank: the volume covers %.0f%% of the view (> 20%%)"
                     % (model, 100 * lit))
            if model == "Emission Only":  # the only model whose light exceeds its alpha
                pt.check(one.max() < 255, "%s, 1 rank: no channel saturates (max %d)"
                         % (model, one.max()))
            if model == EMISSION_BRIGHT:  # the pieces' light sums past 255
                saturated = (one.max(axis=2) == 255).mean()
                pt.check(saturated > 0.01, "%s, 1 rank: %.1f%% of the pixels saturate (> 1%%)"
                         % (model, 100 * saturated))
            for ranks in (2, 3):
                other = images[ranks].get(model)
                if not pt.check(other is not None, "%s: %d-rank image written" % (model, ranks)):
                    continue
                diff = abs(other - one).max()
                bound = (2 if model == LIT_BY_ENVIRONMENT else 1) if model in GATHERED \
                    else 2 * ranks - 1
                pt.check(diff <= bound, "%s: %d ranks vs 1, max diff %d <= %d levels"
                         % (model, ranks, diff, bound))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    pt.finish()


if __name__ == "__main__":
    main()
