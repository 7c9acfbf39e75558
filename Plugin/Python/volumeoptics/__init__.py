"""VolumeOptics: N. Max's optical models for direct volume rendering.

The VTK classes of the VolumeOptics module (vtkOpticalModelVolumeMapper,
vtkOpticalModelRayCaster), wrapped against ParaView's VTK: import this package in
pvpython / pvbatch (or a Python that imports ParaView's ``vtkmodules``).
"""

from .VolumeOptics import *  # noqa: F401,F403
