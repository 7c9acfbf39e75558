"""Client-server test of VolumeOpticsPlugin: a pvserver renders what built-in renders.

Starts `pvserver` (next to this pvpython) on a free port, connects, loads the plugin on
both sides (the call documented in docs/paraview.md), renders the Wavelet scene of
plugin_testing with each optical model, then disconnects, renders the same scene in a
built-in session and compares.

Expected: the same mapper renders the same data on the same camera in both sessions,
and ParaView sends the server's screenshot to the client losslessly, so the images are
equal up to the 8-bit rounding of one composite (tolerance 1 level per channel).

The view keeps ParaView's default FXAA on (checked): a remote render applies FXAA to the
composited image, volumes included, unlike a local one, and the images differed by 7-11
levels near the volume's silhouette until the representation turned FXAA off in
distributed rendering (vtkOpticalModelVolumeRepresentation::KeepVolumeOutOfFXAA).

Multiple scattering with a grey background, its environment light: the server renders
over black and adds the background after compositing, so the mapper is given the view's
background (vtkOpticalModelVolumeMapper::SetCompositedBackground). Its paths depend on
the seed and the pixel only, so the float images are equal; the 8-bit blends differ as
derived in TestPluginParallel.py (tolerance 2 levels).

Loading the plugin on the server only (LoadPlugin(..., remote=True) alone) used to make
the client abort (SIGABRT in vtkSIProxy) as soon as image data was shown. A child
pvpython does exactly that, shows and renders a Wavelet, then loads the plugin on the
client too: it must exit normally (no signal), render the image data with ParaView's own
representations, offer no "Optical Model Volume", and print the server's message that
says to load the plugin on the client first, then the client's message that the server
was loaded first (VolumeOpticsPluginInitializer.h). Another child loads the plugin in
its built-in session first (as the GUI does at start-up), then connects and loads it on
the server: the new session must offer "Optical Model Volume" (the plugin marks every
remote session its client opens).

Usage: pvpython TestPluginClientServer.py PLUGIN   (under xvfb-run)
"""

import os
import subprocess
import sys
import time

from paraview import servermanager
from paraview.simple import Connect, Disconnect, LoadPlugin

import plugin_testing as pt

SIZE = 96
LIT_BY_ENVIRONMENT = "Multiple Scattering, grey environment"
ENVIRONMENT = [0.4, 0.4, 0.4]


def start_server():
    """Starts pvserver on a free port; returns (process, port) once it accepts."""
    exe = pt.paraview_executable("pvserver")
    for _ in range(3):  # another process may take the port between pick and bind
        port = pt.free_port()
        server = subprocess.Popen([exe, "--server-port=%d" % port], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True)
        deadline = time.time() + 60
        for line in server.stdout:
            if "Accepting connection" in line:
                return server, port
            if time.time() > deadline:
                break
        server.kill()
        server.wait()
    sys.exit("pvserver did not start")


def render_models(plugin, remote):
    """Loads the plugin as the session needs and renders each model; {model: pixels}."""
    LoadPlugin(plugin, remote=False, ns=globals())
    if remote:
        LoadPlugin(plugin, remote=True, ns=globals())
    view = pt.render_view(SIZE)
    pt.check(view.UseFXAA == 1, "%s: FXAA on, ParaView's default" % ("client-server" if remote
                                                                      else "built-in"))
    _, display = pt.wavelet_scene(view)
    pt.exact_per_cell(display)
    pt.front_camera(view)
    images = {}
    for model in pt.MODELS:
        display.OpticalModel = model
        view.Background = pt.background_for(model)
        images[model] = pt.capture(view, "%s-%s" % ("cs" if remote else "builtin",
                                                     model.replace(" ", "")), SIZE)
    # Multiple scattering lit by a grey environment (the background): the server renders
    # over black and the background is added after compositing.
    display.Traversal = "Equidistant"  # what the scattering models integrate with
    display.Quadrature = "Midpoint"
    display.SamplesPerPixel = 4
    display.Seed = 7
    display.OpticalModel = "Multiple Scattering"
    view.Background = ENVIRONMENT
    images[LIT_BY_ENVIRONMENT] = pt.capture(view, "%s-environment" % ("cs" if remote
                                                                      else "builtin"), SIZE)
    return images


def child_session(plugin, local_first):
    """The child: loads the plugin built-in first (local_first) or on the server only
    (and then on the client), shows and renders a Wavelet and prints its types."""
    from paraview.simple import Render, Show, Wavelet
    if local_first:
        LoadPlugin(plugin, remote=False, ns=globals())
    server, port = start_server()
    try:
        Disconnect()
        Connect("localhost", port)
        LoadPlugin(plugin, remote=True, ns=globals())
        view = pt.render_view(32)
        display = Show(Wavelet(), view)
        if local_first:
            display.Representation = "Optical Model Volume"
        Render(view)
        print("TYPES %s" % "|".join(display.GetProperty("RepresentationTypesInfo")), flush=True)
        print("RENDERED", flush=True)
        if not local_first:
            LoadPlugin(plugin, remote=False, ns=globals())
            print("CLIENT LOADED", flush=True)
        Disconnect()
    finally:
        server.terminate()
        server.wait(timeout=30)
    os._exit(0)


def run_child(plugin, mode):
    child = subprocess.run([pt.paraview_executable("pvpython"), os.path.abspath(__file__), plugin,
                            mode], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=180)
    return child.returncode, child.stdout


def check_local_first(plugin):
    code, out = run_child(plugin, "--local-first")
    types = [line for line in out.splitlines() if line.startswith("TYPES ")]
    pt.check(code == 0 and len(types) == 1 and "Optical Model Volume" in types[0]
             and "RENDERED" in out,
             "built-in load, then connect and remote=True: Optical Model Volume offered (code %d)"
             % code)
    if code != 0 or not types:
        print(out[-3000:])


def check_remote_only(plugin):
    code, out = run_child(plugin, "--remote-only")
    pt.check(code == 0, "remote=True alone: the client exits normally (code %d%s)"
             % (code, ", a signal" if code < 0 else ""))
    pt.check("RENDERED" in out, "remote=True alone: image data is shown and rendered")
    types = [line for line in out.splitlines() if line.startswith("TYPES ")]
    pt.check(len(types) == 1 and "Outline" in types[0] and "Optical Model Volume" not in types[0],
             "remote=True alone: ParaView's representations, no Optical Model Volume (%s)"
             % (types[0][:80] if types else "none listed"))
    pt.check("Load the plugin on the client too" in out,
             "remote=True alone: the server's message says to load it on the client too")
    pt.check("CLIENT LOADED" in out and "loaded on the server before the client" in out,
             "then remote=False: the client says the server was loaded first")
    if code != 0 or "CLIENT LOADED" not in out:
        print(out[-3000:])


def main():
    plugin = pt.plugin_path()
    if "--remote-only" in sys.argv or "--local-first" in sys.argv:
        child_session(plugin, local_first="--local-first" in sys.argv)
    check_remote_only(plugin)
    check_local_first(plugin)
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    server, port = start_server()
    try:
        Disconnect()
        Connect("localhost", port)
        pt.check(servermanager.ActiveConnection.IsRemote(), "connected to pvserver on port %d"
                 % port)
        remote_images = render_models(plugin, remote=True)
        Disconnect()
    finally:
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
    Connect()
    builtin_images = render_models(plugin, remote=False)
    for model, image in builtin_images.items():
        background = [255 * c for c in (ENVIRONMENT if model == LIT_BY_ENVIRONMENT
                                        else pt.background_for(model))]
        lit = (abs(image - background).max(axis=2) > 8).mean()
        pt.check(lit > 0.2, "%s built-in: the volume covers %.0f%% of the view (> 20%%)"
                 % (model, 100 * lit))
        diff = abs(remote_images[model] - image).max()
        bound = 2 if model == LIT_BY_ENVIRONMENT else 1
        pt.check(diff <= bound, "%s: client-server image equals built-in (max diff %d <= %d)"
                 % (model, diff, bound))
    pt.finish()


if __name__ == "__main__":
    main()
