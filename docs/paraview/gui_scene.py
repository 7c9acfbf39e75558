# Run by the ParaView GUI (paraview --script=gui_scene.py): loads the plugin given in
# $VOLUMEOPTICS_PLUGIN, shows a Wavelet as "Optical Model Volume" so that the
# Properties panel shows the "Optical Model" group.
import os
from paraview.simple import (GetActiveViewOrCreate, GetColorTransferFunction,
                             GetOpacityTransferFunction, LoadPlugin,
                             Render, SetActiveSource, Show, Wavelet)

LoadPlugin(os.environ["VOLUMEOPTICS_PLUGIN"], remote=False, ns=globals())
wavelet = Wavelet()
SetActiveSource(wavelet)
view = GetActiveViewOrCreate("RenderView")
display = Show(wavelet, view)
display.Representation = "Optical Model Volume"
display.ColorArrayName = ["POINTS", "RTData"]
lut = GetColorTransferFunction("RTData")  # ParaView's default colour map
opacity = GetOpacityTransferFunction("RTData")
lo, hi = wavelet.PointData["RTData"].GetRange()
opacity.Points = [lo, 0.0, 0.5, 0.0, hi, 0.3, 0.5, 0.0]
display.LookupTable = lut
display.ScalarOpacityFunction = opacity
display.ScalarOpacityUnitDistance = 2.0
display.OpticalModel = os.environ.get("VOLUMEOPTICS_MODEL", "Emission and Absorption")
view.ResetCamera()
Render(view)
if display.OpticalModel == "Auto":
    # What the panel's "Show Last Plan" button does: the Plan field then shows the plan.
    display.SMProxy.InvokeCommand("ShowOpticalModelPlan")
    display.SMProxy.UpdatePropertyInformation()
