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
  </ProxyGroup>
</ServerManagerConfiguration>
