<ServerManagerConfiguration>
  <!-- Levoy's (1988) classification and shading as ParaView filters, in the
       "VolumeOptics" category. Their output is image data that the "Optical Model
       Volume" representation renders: the classifier's "Opacity" array as a scalar to
       colour by, the shader's 4-component "RGBA" array with Map Scalars off (the
       mapper then reads it as pre-classified colour and opacity). -->
  <ProxyGroup name="filters">
    <SourceProxy name="LevoyClassifier" class="vtkLevoyClassifier" label="Levoy Classifier">
      <Documentation short_help="Levoy's gradient-based opacity classification.">
        Gives every point an opacity from its scalar value and gradient magnitude by one
        of Levoy's classifiers (output point array "Opacity"; optionally
        "GradientMagnitude" and "Normals"). Isovalue Contours: each contour (value,
        opacity, thickness in world units) shows a surface about twice the thickness
        wide. Region Boundaries: tissues (value, opacity) in increasing value order; the
        opacity between neighbours is scaled by Gradient Scale times the gradient
        magnitude, so only the boundaries show.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups"><Group name="sources" /><Group name="filters" /></ProxyGroupDomain>
        <DataTypeDomain name="input_type"><DataType value="vtkImageData" /></DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" number_of_components="1" />
        <Documentation>Image data with a one-component point scalar array.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties><Property name="Input" function="Input" /></RequiredProperties>
        </ArrayListDomain>
        <Documentation>The scalar array classified.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="ClassificationMode" label="Classification Mode"
                         command="SetClassificationMode" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Isovalue Contours" />
          <Entry value="1" text="Region Boundaries" />
        </EnumerationDomain>
        <Documentation>Which of Levoy's two classifiers.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="IsoValues" label="Iso Values"
                            command="AddIsoValue" clean_command="RemoveAllIsoValues"
                            repeat_command="1" number_of_elements_per_command="3"
                            number_of_elements="0" default_values="none">
        <Documentation>
          Contours as (value in scalar units, opacity in [0, 1], thickness in world
          units > 0) triples.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="ClassificationMode" value="0" />
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Tissues" label="Tissues"
                            command="AddTissue" clean_command="RemoveAllTissues"
                            repeat_command="1" number_of_elements_per_command="2"
                            number_of_elements="0" default_values="none">
        <Documentation>
          Tissues as (value, opacity in [0, 1]) pairs, in strictly increasing value order.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="ClassificationMode" value="1" />
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="GradientScale" label="Gradient Scale"
                            command="SetGradientScale" number_of_elements="1" default_values="1">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>
          World length per scalar unit scaling the gradient magnitude into an opacity
          factor (Region Boundaries; Levoy's formula is 1).
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="ClassificationMode" value="1" />
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="ComputeGradientMagnitude" label="Compute Gradient Magnitude"
                         command="SetComputeGradientMagnitude" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Also output the "GradientMagnitude" point array.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ComputeNormals" label="Compute Normals"
                         command="SetComputeNormals" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Also output Levoy's normals ("Normals", towards higher values).</Documentation>
      </IntVectorProperty>
      <Hints><ShowInMenu category="VolumeOptics" /></Hints>
    </SourceProxy>

    <SourceProxy name="LevoyShader" class="vtkLevoyShader" label="Levoy Shader">
      <Documentation short_help="Levoy's per-voxel Phong shading into an RGBA volume.">
        Shades every point by Phong's model with the scalar's gradient as the normal and
        the colour map as the colour, and copies the opacity array (the Levoy
        Classifier's "Opacity"): the 4-component point array "RGBA" (colour not
        premultiplied, opacity in [0, 1]). Show it as "Optical Model Volume" coloured by
        RGBA with Map Scalars off.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups"><Group name="sources" /><Group name="filters" /></ProxyGroupDomain>
        <DataTypeDomain name="input_type"><DataType value="vtkImageData" /></DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" number_of_components="1" />
        <Documentation>Image data with a scalar array and an opacity array.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties><Property name="Input" function="Input" /></RequiredProperties>
        </ArrayListDomain>
        <Documentation>The scalar array shaded (its gradient is the normal).</Documentation>
      </StringVectorProperty>
      <StringVectorProperty name="OpacityArrayName" label="Opacity Array"
                            command="SetOpacityArrayName" number_of_elements="1"
                            default_values="Opacity">
        <Documentation>The point array holding the opacity.</Documentation>
      </StringVectorProperty>
      <ProxyProperty name="ColorTransferFunction" label="Color Transfer Function"
                     command="SetColorTransferFunction">
        <ProxyGroupDomain name="groups"><Group name="lookup_tables" /></ProxyGroupDomain>
        <Documentation>The colour transfer function c(f) (required).</Documentation>
      </ProxyProperty>
      <DoubleVectorProperty name="Ambient" command="SetAmbient" number_of_elements="1" default_values="0.1">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Ambient coefficient ka.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Diffuse" command="SetDiffuse" number_of_elements="1" default_values="0.7">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Diffuse coefficient kd.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Specular" command="SetSpecular" number_of_elements="1" default_values="0.2">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Specular coefficient ks.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SpecularPower" label="Specular Power" command="SetSpecularPower"
                            number_of_elements="1" default_values="10">
        <DoubleRangeDomain name="range" min="0" max="128" />
        <Documentation>Specular exponent n.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="ViewDirection" label="View Direction" command="SetViewDirection"
                            number_of_elements="3" default_values="0 0 -1">
        <Documentation>
          Direction of projection (from the eye into the scene) for the specular term and
          the headlight; the shading is computed once for this direction.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="TwoSidedLighting" label="Two Sided Lighting"
                         command="SetTwoSidedLighting" number_of_elements="1" default_values="1"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Light both sides of a surface (the normal faces the eye).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="DepthCueing" label="Depth Cueing" command="SetDepthCueing"
                         number_of_elements="1" default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Divide diffuse and specular by k1 + k2 d (Levoy's depth cue).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="DepthCueConstant" label="Depth Cue Constant"
                            command="SetDepthCueConstant" number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>k1 > 0.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="DepthCueSlope" label="Depth Cue Slope"
                            command="SetDepthCueSlope" number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>k2 >= 0, per world length.</Documentation>
      </DoubleVectorProperty>
      <Hints><ShowInMenu category="VolumeOptics" /></Hints>
    </SourceProxy>

    <SourceProxy name="OpticalModelRayCaster" class="vtkPVOpticalModelRayCaster"
                 label="Optical Model Ray Caster">
      <Documentation short_help="Window-free volume rendering into a Radiance image.">
        Renders the input volume as the Optical Model Volume representation does, with no
        render window: the camera and the transfer functions are settings. The output is
        a 2-D image of Output Size pixels with the point arrays "Radiance" (premultiplied
        linear RGBA) and "Transmittance" (the fraction of the background seen through
        the volume): show it in a render view as a Slice coloured by Radiance with Map
        Scalars off, or in a spreadsheet view.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups"><Group name="sources" /><Group name="filters" /></ProxyGroupDomain>
        <DataTypeDomain name="input_type"><DataType value="vtkImageData" /></DataTypeDomain>
        <InputArrayDomain name="input_array" number_of_components="1" />
        <Documentation>Image data with a one-component point or cell scalar array.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties><Property name="Input" function="Input" /></RequiredProperties>
        </ArrayListDomain>
        <Documentation>The scalar array rendered.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="OpticalModel" label="Optical Model" command="SetOpticalModel"
                         number_of_elements="1" default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Emission Only" />
          <Entry value="1" text="Absorption Only" />
          <Entry value="2" text="Emission and Absorption" />
        </EnumerationDomain>
        <Documentation>As the representation's Optical Model.</Documentation>
      </IntVectorProperty>
      <ProxyProperty name="ColorTransferFunction" label="Color Transfer Function"
                     command="SetColorTransferFunction">
        <ProxyGroupDomain name="groups"><Group name="lookup_tables" /></ProxyGroupDomain>
        <Documentation>The colour transfer function (required).</Documentation>
      </ProxyProperty>
      <ProxyProperty name="ScalarOpacityFunction" label="Scalar Opacity Function"
                     command="SetScalarOpacityFunction">
        <ProxyGroupDomain name="groups"><Group name="piecewise_functions" /></ProxyGroupDomain>
        <Documentation>The opacity transfer function (required).</Documentation>
      </ProxyProperty>
      <DoubleVectorProperty name="ScalarOpacityUnitDistance" label="Scalar Opacity Unit Distance"
                            command="SetScalarOpacityUnitDistance" number_of_elements="1"
                            default_values="1">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>World length over which the opacity function's value applies.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="InterpolationType" label="Interpolation Type"
                         command="SetInterpolationType" number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Nearest" />
          <Entry value="1" text="Linear" />
        </EnumerationDomain>
        <Documentation>How the scalar is interpolated between points (as the Volume's).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="OutputSize" label="Output Size" command="SetOutputSize"
                         number_of_elements="2" default_values="256 256">
        <IntRangeDomain name="range" min="1 1" />
        <Documentation>Width and height of the output image in pixels.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="CameraPosition" label="Camera Position"
                            command="SetCameraPosition" number_of_elements="3"
                            default_values="0 0 1">
        <Documentation>The eye, world coordinates.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraFocalPoint" label="Camera Focal Point"
                            command="SetCameraFocalPoint" number_of_elements="3"
                            default_values="0 0 0">
        <Documentation>The point looked at, world coordinates.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraViewUp" label="Camera View Up"
                            command="SetCameraViewUp" number_of_elements="3"
                            default_values="0 1 0">
        <Documentation>The up direction of the image.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraViewAngle" label="Camera View Angle"
                            command="SetCameraViewAngle" number_of_elements="1"
                            default_values="30">
        <DoubleRangeDomain name="range" min="0" max="180" />
        <Documentation>Vertical view angle in degrees (perspective).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="CameraParallelProjection" label="Camera Parallel Projection"
                         command="SetCameraParallelProjection" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Parallel instead of perspective projection.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="CameraParallelScale" label="Camera Parallel Scale"
                            command="SetCameraParallelScale" number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>Half the image height in world units (parallel projection).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SampleDistance" label="Sample Distance"
                            command="SetSampleDistance" number_of_elements="1" default_values="-1">
        <DoubleRangeDomain name="range" min="-1" />
        <Documentation>As the representation's (-1: automatic, half the smallest spacing).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="Traversal" label="Traversal" command="SetTraversal"
                         number_of_elements="1" default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Equidistant" />
          <Entry value="1" text="Voxel Walk" />
          <Entry value="2" text="Cell Walk" />
        </EnumerationDomain>
        <Documentation>As the representation's Traversal.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Quadrature" label="Quadrature" command="SetQuadrature"
                         number_of_elements="1" default_values="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Riemann" />
          <Entry value="1" text="Midpoint" />
          <Entry value="2" text="Trapezoid" />
          <Entry value="3" text="Analytic" />
          <Entry value="4" text="Preintegrated" />
        </EnumerationDomain>
        <Documentation>As the representation's Quadrature.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="EarlyTerminationError" label="Early Termination Error"
                            command="SetEarlyTerminationError" number_of_elements="1"
                            default_values="0.001" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>As the representation's Early Termination Error.</Documentation>
      </DoubleVectorProperty>
      <Hints><ShowInMenu category="VolumeOptics" /></Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
