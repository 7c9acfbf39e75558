"""VolumeOptics: N. Max's optical models for direct volume rendering.

The VTK classes of the VolumeOptics module, wrapped against ParaView's VTK:

- vtkOpticalModelVolumeMapper: the CPU ray-casting volume mapper (optical models,
  traversals, quadratures, blend modes, clipping and cropping);
- vtkOpticalModelRayCaster: the window-free ray caster (Radiance and Transmittance
  images of a camera's view);
- vtkLevoyClassifier: Levoy's gradient-based opacity classification;
- vtkLevoyShader: Levoy's per-voxel Phong shading into a pre-classified RGBA volume.
- vtkOpticalModelEffectPlan: what an OpticalModel of AUTO decided for the last render
  (effects kept and skipped, step, error bounds and estimate).
- vtkOpenDXReader: a reader of OpenDX regular-grid files (.dx: ASCII or binary, either
  byte order), e.g. the storm simulation's cloud water of the gallery;
- vtkTornadoSource: Crawfis' procedural tornado (velocity, and its magnitude) on a grid.

In pvpython / pvbatch, `import volumeoptics` works once the plugin is loaded
(LoadPlugin): the plugin carries this file and finds the compiled module next to its
own library (lib/pythonX.Y/site-packages/volumeoptics, three directories up from
lib/paraview-5.11/plugins/VolumeOpticsPlugin/). With that directory on PYTHONPATH it
works without the plugin too.
"""

import os
import sys


def _compiled_module_directory():
    """The directory holding the compiled VolumeOptics module, or None."""
    here = os.path.dirname(globals().get("__file__") or "")
    if here and any(name.startswith("VolumeOptics") and not name.endswith(".py")
                    for name in os.listdir(here)):
        return here
    # Embedded in the plugin: look next to the loaded plugin's library.
    try:
        from paraview import servermanager
        info = servermanager.vtkSMProxyManager.GetProxyManager().GetPluginManager() \
            .GetLocalInformation()
        plugins = [info.GetPluginFileName(i) for i in range(info.GetNumberOfPlugins())
                   if info.GetPluginName(i) == "VolumeOpticsPlugin" and info.GetPluginLoaded(i)]
    except Exception:  # not in ParaView, or no plugin information
        plugins = []
    site = "python%d.%d" % sys.version_info[:2]
    for plugin in plugins:
        lib = os.path.normpath(os.path.join(os.path.dirname(plugin), "..", "..", ".."))
        for candidate in (os.path.join(lib, site, "site-packages", "volumeoptics"),
                          os.path.join(lib, "python3", "dist-packages", "volumeoptics")):
            if os.path.isdir(candidate):
                return candidate
    return None


_directory = _compiled_module_directory()
if _directory is None:
    raise ImportError("volumeoptics: the compiled VolumeOptics module was found neither "
                      "next to this file nor next to a loaded VolumeOpticsPlugin")
__path__ = [_directory]  # submodules (the compiled VolumeOptics) come from there

from .VolumeOptics import *  # noqa: E402,F401,F403
