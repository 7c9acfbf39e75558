"""Test of the Python wrapping of VolumeOptics against ParaView's VTK.

Imports the `volumeoptics` package (built by Plugin/CMakeLists.txt), checks the
wrapped mapper's settings and renders a Wavelet volume window-free with
vtkOpticalModelRayCaster, checking each optical model's signature in the float
output:

- every value finite, transmittance in [0, 1], alpha == 1 - transmittance;
- emission only: nothing is absorbed (transmittance 1 everywhere), light where the
  volume is;
- absorption only: no light (RGB 0 everywhere), transmittance < 1 where the volume is;
- emission + absorption: both; front-to-back and back-to-front agree.
Rays that miss the volume (image corners) carry no light and full transmittance.

Usage: pvpython TestVolumeOpticsPython.py   (with the package's directory on PYTHONPATH)
Exits 125 (skipped) if the package is not importable, unless
VOLUMEOPTICS_EXPECT_PYTHON=1. Needs no display.
"""

import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
from vtkmodules.vtkRenderingCore import (vtkCamera, vtkColorTransferFunction,
                                         vtkVolumeProperty)
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction

try:
    from volumeoptics import vtkOpticalModelRayCaster, vtkOpticalModelVolumeMapper
except ImportError as error:
    if os.environ.get("VOLUMEOPTICS_EXPECT_PYTHON") == "1":
        raise
    print("skip  volumeoptics is not importable (%s)" % error)
    sys.exit(125)  # CTest SKIP_RETURN_CODE

FAILURES = []
SIZE = 48


def check(condition, message):
    print(("ok    " if condition else "FAIL  ") + message)
    if not condition:
        FAILURES.append(message)


def check_mapper():
    mapper = vtkOpticalModelVolumeMapper()
    check(mapper.IsA("vtkVolumeMapper"), "vtkOpticalModelVolumeMapper is a vtkVolumeMapper")
    check(mapper.GetOpticalModel() == vtkOpticalModelVolumeMapper.EMISSION_ABSORPTION,
          "default optical model is EMISSION_ABSORPTION")
    mapper.SetOpticalModelToAbsorptionOnly()
    check(mapper.GetOpticalModel() == vtkOpticalModelVolumeMapper.ABSORPTION_ONLY == 1,
          "SetOpticalModelToAbsorptionOnly")
    mapper.SetOpticalModel(7)
    check(mapper.GetOpticalModel() == vtkOpticalModelVolumeMapper.AUTO == 6,
          "OpticalModel is clamped to [0, 6] (6: AUTO)")
    mapper.SetCompositingOrderToBackToFront()
    check(mapper.GetCompositingOrder() == vtkOpticalModelVolumeMapper.BACK_TO_FRONT,
          "SetCompositingOrderToBackToFront")
    mapper.SetSampleDistance(0.25)
    mapper.SetEarlyTerminationError(2.0)
    check(mapper.GetSampleDistance() == 0.25 and mapper.GetEarlyTerminationError() == 1.0,
          "SampleDistance set, EarlyTerminationError clamped to 1")
    check("OpticalModel: Auto" in str(mapper), "PrintSelf through str()")


def make_caster():
    source = vtkRTAnalyticSource()  # Wavelet: 21^3 points in [-10, 10]^3
    source.Update()
    lo, hi = source.GetOutput().GetPointData().GetScalars().GetRange()

    colour = vtkColorTransferFunction()
    colour.AddRGBPoint(lo, 1.0, 0.3, 0.0)
    colour.AddRGBPoint(hi, 1.0, 1.0, 0.2)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo, 0.0)
    opacity.AddPoint(hi, 0.15)
    prop = vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(2.0)
    prop.SetInterpolationTypeToLinear()

    camera = vtkCamera()
    camera.SetFocalPoint(0.0, 0.0, 0.0)
    camera.SetPosition(0.0, 0.0, 60.0)
    camera.SetViewUp(0.0, 1.0, 0.0)
    camera.SetViewAngle(30.0)

    caster = vtkOpticalModelRayCaster()
    caster.SetInputConnection(source.GetOutputPort())
    caster.SetVolumeProperty(prop)
    caster.SetCamera(camera)
    caster.SetOutputSize(SIZE, SIZE)
    caster.SetSampleDistance(0.5)
    return caster


def render(caster, model, order=0):
    caster.SetOpticalModel(model)
    caster.SetCompositingOrder(order)
    caster.Update()
    out = caster.GetOutput()
    check(out.GetDimensions()[:2] == (SIZE, SIZE), "model %d: output is %dx%d"
          % (model, SIZE, SIZE))
    rgba = vtk_to_numpy(out.GetPointData().GetArray("Radiance")).reshape(SIZE, SIZE, 4)
    trans = vtk_to_numpy(out.GetPointData().GetArray("Transmittance")).reshape(SIZE, SIZE)
    check(np.isfinite(rgba).all() and np.isfinite(trans).all(),
          "model %d: no NaN or infinity" % model)
    check(trans.min() >= 0.0 and trans.max() <= 1.0 + 1e-6,
          "model %d: transmittance in [0, 1]" % model)
    check(np.allclose(rgba[:, :, 3], 1.0 - trans, atol=1e-5),
          "model %d: alpha == 1 - transmittance" % model)
    check(caster.GetLastNumberOfSamples() > 0, "model %d: segments integrated" % model)
    return rgba.astype(np.float64), trans.astype(np.float64)


def main():
    check_mapper()
    caster = make_caster()
    mid = SIZE // 2
    corner = (slice(0, 3), slice(0, 3))

    rgba, trans = render(caster, vtkOpticalModelVolumeMapper.EMISSION_ONLY)
    check(np.allclose(trans, 1.0), "emission only: nothing absorbed")
    check(rgba[mid, mid, 0] > 0.05, "emission only: light at the centre (red %.3f)"
          % rgba[mid, mid, 0])
    check(np.allclose(rgba[corner], 0.0), "emission only: no light in the corners")

    rgba, trans = render(caster, vtkOpticalModelVolumeMapper.ABSORPTION_ONLY)
    check(np.allclose(rgba[:, :, :3], 0.0), "absorption only: no light anywhere")
    check(trans[mid, mid] < 0.9, "absorption only: centre transmittance %.3f < 0.9"
          % trans[mid, mid])
    check(np.allclose(trans[corner], 1.0), "absorption only: corners fully transmitted")

    rgba, trans = render(caster, vtkOpticalModelVolumeMapper.EMISSION_ABSORPTION)
    check(0.0 < trans[mid, mid] < 1.0 and rgba[mid, mid, 0] > rgba[mid, mid, 2] >= 0.0,
          "emission + absorption: centre lit with the TF's colour and partly transparent")
    check(np.allclose(rgba[corner], 0.0) and np.allclose(trans[corner], 1.0),
          "emission + absorption: corners empty")
    caster.SetEarlyTerminationError(0.0)
    rgba_btf, trans_btf = render(caster, vtkOpticalModelVolumeMapper.EMISSION_ABSORPTION,
                                 vtkOpticalModelVolumeMapper.BACK_TO_FRONT)
    diff = max(abs(rgba_btf - rgba).max(), abs(trans_btf - trans).max())
    check(diff < 2e-3, "front-to-back and back-to-front agree (max diff %.2g)" % diff)

    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
