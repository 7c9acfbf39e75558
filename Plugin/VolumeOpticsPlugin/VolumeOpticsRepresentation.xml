<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <!-- The volume representation of image data (UniformGridVolumeRepresentation) with
         vtkOpticalModelVolumeMapper in place of ParaView's volume mapper; it inherits all
         of the base proxy's properties and adds the mapper's settings. -->
    <RepresentationProxy name="OpticalModelVolumeRepresentation"
                         class="vtkOpticalModelVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         base_proxygroup="representations"
                         base_proxyname="UniformGridVolumeRepresentation">
      <Documentation short_help="Volume rendering with N. Max's optical models.">
        Volume rendering of image data by CPU ray casting with a selectable optical
        model (N. Max, "Optical Models for Direct Volume Rendering", 1995). The colour
        and opacity transfer functions, the scalar opacity unit distance, the
        interpolation type, the blend mode (with its isosurfaces and slice plane) and
        cropping act as in the Volume representation. Shading, gradient opacity, 2D
        transfer functions and a separate opacity array are not supported: the mapper
        warns and renders without them.
      </Documentation>

      <IntVectorProperty name="OpticalModel"
                         label="Optical Model"
                         command="SetOpticalModel"
                         number_of_elements="1"
                         default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Emission Only" />
          <Entry value="1" text="Absorption Only" />
          <Entry value="2" text="Emission and Absorption" />
          <Entry value="3" text="Single Scattering" />
          <Entry value="4" text="Single Scattering with Shadows" />
          <Entry value="5" text="Multiple Scattering" />
          <Entry value="6" text="Auto" />
        </EnumerationDomain>
        <Documentation>
          How the medium interacts with light along each ray. Emission Only: the medium
          glows with colour times opacity per scalar opacity unit distance and absorbs
          nothing (additive). Absorption Only: the medium attenuates the background by its
          opacity and the colour transfer function is ignored (an X-ray). Emission and
          Absorption: the colour transfer function is the radiance of the medium and the
          opacity transfer function its extinction (the usual composite volume rendering).
          The scattering models read the colour transfer function as the single-scattering
          albedo and the opacity as extinction, lit by the view's lights (Single
          Scattering; with Shadows: each light attenuated on its way; Multiple Scattering:
          Monte Carlo, the background as environment light). Auto: the cheapest model and
          sampling that reproduce Full Model within Target Error (docs/effect-plan.md).
          With several ranks, Single Scattering with Shadows and Multiple Scattering are
          rendered by rank 0 from the whole volume, gathered from the pieces
          (docs/paraview.md).
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="TargetError"
                            label="Target Error"
                            command="SetTargetError"
                            number_of_elements="1"
                            default_values="0.001">
        <DoubleRangeDomain name="range" min="1e-9" max="1000" />
        <Documentation>
          Auto only: the largest absolute error per channel of the displayed pixel
          (radiance units) that the plan allows.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" value="6" />
        </Hints>
      </DoubleVectorProperty>

      <IntVectorProperty name="FullModel"
                         label="Full Model"
                         command="SetFullModel"
                         number_of_elements="1"
                         default_values="2"
                         panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Emission Only" />
          <Entry value="1" text="Absorption Only" />
          <Entry value="2" text="Emission and Absorption" />
          <Entry value="3" text="Single Scattering" />
          <Entry value="4" text="Single Scattering with Shadows" />
          <Entry value="5" text="Multiple Scattering" />
        </EnumerationDomain>
        <Documentation>
          Auto only: the model whose image Auto reproduces, dropping what the scene does
          not need.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" value="6" />
        </Hints>
      </IntVectorProperty>

      <IntVectorProperty name="SamplesPerPixel"
                         label="Samples Per Pixel"
                         command="SetSamplesPerPixel"
                         number_of_elements="1"
                         default_values="1">
        <IntRangeDomain name="range" min="1" max="1048576" />
        <Documentation>
          Multiple Scattering: light paths per pixel and render; still renders of an
          unchanged scene add up. Single scattering with Jitter: the jittered sample
          lattices averaged. Shown for the scattering models and Auto.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" values="3 4 5 6" />
        </Hints>
      </IntVectorProperty>

      <IntVectorProperty name="Seed"
                         label="Seed"
                         command="SetSeed"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" />
        <Documentation>Key of the scattering models' random numbers (the same image for any
          thread count). Shown for the scattering models and Auto.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" values="3 4 5 6" />
        </Hints>
      </IntVectorProperty>

      <IntVectorProperty name="ShadowMethod"
                         label="Shadow Method"
                         command="SetShadowMethod"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Shadow Rays" />
          <Entry value="1" text="Light Volume" />
        </EnumerationDomain>
        <Documentation>
          Single Scattering with Shadows: a shadow ray per sample and light, or a
          light-transmittance volume per light computed once per light, transfer function
          or volume change (faster, its error in docs/scattering.md).
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" values="4 6" />
        </Hints>
      </IntVectorProperty>

      <IntVectorProperty name="ProgressiveLevels"
                         label="Progressive Levels"
                         command="SetProgressiveLevels"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="16" />
        <Documentation>
          Progressive refinement of still renders: first every 2^n-th pixel, then the
          pixels in between, level by level (0: off). The finished image is the same.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="MaximumImageSampleDistance"
                            label="Maximum Image Sample Distance"
                            command="SetMaximumImageSampleDistance"
                            number_of_elements="1"
                            default_values="10"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="1" max="64" />
        <Documentation>
          While interacting: the coarsest image sampling (pixels per ray, each way) the
          level of detail may use to meet the view's interactive frame rate.
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="CompositingOrder"
                         label="Compositing Order"
                         command="SetCompositingOrder"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Front to Back" />
          <Entry value="1" text="Back to Front" />
        </EnumerationDomain>
        <Documentation>
          Order in which samples are composited along each ray. Both give the same image
          up to rounding; only front-to-back can stop rays early.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="SampleDistance"
                            label="Sample Distance"
                            command="SetSampleDistance"
                            number_of_elements="1"
                            default_values="-1">
        <DoubleRangeDomain name="range" min="-1" />
        <Documentation>
          Distance between samples along a ray, in world units. Smaller values are more
          accurate and slower. A value of 0 or less (the default, -1) is automatic: half
          of the smallest voxel spacing, whatever unit the data is in.
        </Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="EarlyTerminationError"
                            label="Early Termination Error"
                            command="SetEarlyTerminationError"
                            number_of_elements="1"
                            default_values="0.001"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>
          Largest error that early ray termination may add to any colour channel of any
          pixel, in the units of the colour transfer function (0 disables early
          termination).
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="RegularStepTable"
                         label="Regular Step Table"
                         command="SetRegularStepTable"
                         number_of_elements="1"
                         default_values="1"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>
          The fast path for Emission and Absorption and Absorption Only with the
          Equidistant traversal, front to back, the Midpoint or Riemann rule: per-step
          optical depths tabulated once per transfer-function entry and float compositing
          (within a few float roundings of the exact path, docs/settings.md). Off: the
          exact path in double. Ignored in any other setting.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" values="1 2 6" />
        </Hints>
      </IntVectorProperty>

      <IntVectorProperty name="TakePartInDepthPeeling"
                         label="Take Part In Depth Peeling"
                         command="SetTakePartInDepthPeeling"
                         number_of_elements="1"
                         default_values="1"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>
          With the view's depth peeling for volumes and translucent geometry shown, render
          the volume inside the peeling passes, so that translucent surfaces in front of,
          behind and through it are composited in depth order. Off: depth peeling for
          volumes is turned off in the view while this representation is shown; a
          translucent surface in front of the volume is then drawn behind it.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Traversal"
                         label="Traversal"
                         command="SetTraversal"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Equidistant" />
          <Entry value="1" text="Voxel Walk" />
          <Entry value="2" text="Cell Walk" />
        </EnumerationDomain>
        <Documentation>
          How each ray is cut into pieces. Equidistant: Sample Distance apart, anchored at
          the eye. Voxel Walk: every voxel once, weighted by the length of the ray in its
          cell. Cell Walk: every cell once, between exact entry and exit points.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Quadrature"
                         label="Quadrature"
                         command="SetQuadrature"
                         number_of_elements="1"
                         default_values="1"
                         panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Riemann" />
          <Entry value="1" text="Midpoint" />
          <Entry value="2" text="Trapezoid" />
          <Entry value="3" text="Analytic" />
          <Entry value="4" text="Preintegrated" />
        </EnumerationDomain>
        <Documentation>
          Where each piece's medium is taken. Riemann: at the piece's start (first order,
          standard compositing). Midpoint (default) and Trapezoid: second order.
          Analytic: the field linear between the ends, integrated exactly.
          Preintegrated: the field linear between the ends, the TF pre-integrated over each
          piece as one part (exact optical depth, mean colour; much cheaper than Analytic).
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Jitter"
                         label="Jitter"
                         command="SetJitter"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>
          Shift every ray's samples by a reproducible pseudo-random fraction of a step
          (Equidistant only): trades wood-grain artefacts for noise.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="JitterSeed"
                         label="Jitter Seed"
                         command="SetJitterSeed"
                         number_of_elements="1"
                         default_values="0"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" />
        <Documentation>Seed of the jitter's pseudo-random shifts.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Jitter" value="1" />
        </Hints>
      </IntVectorProperty>

      <IntVectorProperty name="AutoAdjustSampleDistances"
                         label="Coarser Sampling While Interacting"
                         command="SetAutoAdjustSampleDistances"
                         number_of_elements="1"
                         default_values="1"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>
          While the view is being interacted with, multiply the sample distance by the
          Interactive Sample Distance Factor. Still renders are not affected.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="InteractiveSampleDistanceFactor"
                            label="Interactive Sample Distance Factor"
                            command="SetInteractiveSampleDistanceFactor"
                            number_of_elements="1"
                            default_values="2"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="1" max="64" />
        <Documentation>Factor on the sample distance during interaction (1 to 64).</Documentation>
      </DoubleVectorProperty>


      <StringVectorProperty name="OpticalModelPlan"
                            label="Plan"
                            command="GetOpticalModelPlan"
                            information_only="1"
                            panel_visibility="default"
                            number_of_elements="1">
        <Documentation>
          Auto only: what the plan of the last render chose (the model, the sample distance,
          the early-termination error, each effect kept or dropped with its error bound),
          as the mapper's vtkOpticalModelEffectPlan describes it; empty when the optical
          model is not Auto or nothing was rendered. Each new plan is also written to the
          log (vtkLogger, verbosity INFO). In the panel: a read-only text field (an
          information property), refreshed by the button "Show Last Plan".
        </Documentation>
        <Hints>
          <Widget type="multi_line" />
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" value="6" />
        </Hints>
      </StringVectorProperty>

      <!-- ParaView's panel updates a representation's information properties only after
           a command button (pqCommandPropertyWidget invokes the command, then updates the
           proxy's information properties); the command itself has nothing to do. -->
      <Property name="ShowOpticalModelPlan"
                label="Show Last Plan"
                command="ShowOpticalModelPlan">
        <Documentation>
          Auto only: reads the plan of the last render into the Plan field above.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="OpticalModel" value="6" />
        </Hints>
      </Property>

      <!-- Settings being added by other work (each: a property here, then a line in the
           "Optical Model" group below): TargetError, ShadowsMethod, SamplesPerPixel,
           ProgressiveRefinement; the scattering models and Auto go into OpticalModel's
           EnumerationDomain. -->
      <!-- End of OpticalModelVolumeRepresentation -->
    </RepresentationProxy>

    <Extension name="UniformGridRepresentation">
      <Documentation>
        Adds "Optical Model Volume" to the representation types of image data.
      </Documentation>
      <RepresentationType subproxy="OpticalModelVolumeRepresentation"
                          text="Optical Model Volume" />
      <SubProxy>
        <Proxy name="OpticalModelVolumeRepresentation"
               proxygroup="representations"
               proxyname="OpticalModelVolumeRepresentation" />
        <!-- Transfer functions, colour array, unit distance, ... follow the Volume
             representation's, so switching between the two keeps the settings. -->
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
        </ShareProperties>
        <ExposedProperties>
          <!-- Shown only for "Optical Model Volume". ParaView's own "Volume Rendering"
               group is shown only for Volume and NVIDIA IndeX, so the base proxy's
               settings this mapper honours are exposed again here, from this subproxy,
               under names prefixed "OpticalModel" (an exposed name must be unique).
               Changes of the Volume representation's values reach this subproxy
               (ShareProperties); changes made here stay here. -->
          <PropertyGroup label="Optical Model">
            <Property name="OpticalModel" />
            <Property name="TargetError" />
            <Property name="FullModel" />
            <Property name="SamplesPerPixel" />
            <Property name="Seed" />
            <Property name="ShadowMethod" />
            <Property name="ProgressiveLevels" />
            <Property name="MaximumImageSampleDistance" />
            <Property name="SampleDistance" />
            <Property name="ScalarOpacityUnitDistance"
                      exposed_name="OpticalModelScalarOpacityUnitDistance" />
            <Property name="BlendMode" exposed_name="OpticalModelBlendMode" />
            <Property name="IsosurfaceValues" exposed_name="OpticalModelIsosurfaceValues" />
            <Property name="SliceFunction" exposed_name="OpticalModelSliceFunction" />
            <Property name="InterpolationType" exposed_name="OpticalModelInterpolationType"
                      panel_visibility="advanced" />
            <Property name="Traversal" />
            <Property name="Quadrature" />
            <Property name="CompositingOrder" />
            <Property name="EarlyTerminationError" />
            <Property name="RegularStepTable" />
            <Property name="TakePartInDepthPeeling" />
            <Property name="Jitter" />
            <Property name="JitterSeed" />
            <Property name="AutoAdjustSampleDistances" />
            <Property name="InteractiveSampleDistanceFactor" />
            <Property name="UseCropping" exposed_name="OpticalModelUseCropping" />
            <Property name="CroppingOrigin" exposed_name="OpticalModelCroppingOrigin"
                      panel_visibility="advanced" />
            <Property name="CroppingScale" exposed_name="OpticalModelCroppingScale"
                      panel_visibility="advanced" />
            <Property name="OpticalModelPlan" />
            <Property name="ShowOpticalModelPlan" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Optical Model Volume" />
            </Hints>
          </PropertyGroup>
          <!-- The volume property's scattering and shading settings, shown where they act
               (three groups of one label: ParaView shows them as one section). -->
          <PropertyGroup label="Scattering">
            <Property name="VolumeAnisotropy" exposed_name="OpticalModelVolumeAnisotropy" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Optical Model Volume" />
              <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                       property="OpticalModel" values="3 4 5 6" />
            </Hints>
          </PropertyGroup>
          <PropertyGroup label="Scattering">
            <Property name="Shade" exposed_name="OpticalModelShade" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Optical Model Volume" />
              <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                       property="OpticalModel" values="3 4 6" />
            </Hints>
          </PropertyGroup>
          <PropertyGroup label="Scattering">
            <Property name="Ambient" exposed_name="OpticalModelAmbient"
                      panel_visibility="advanced" />
            <Property name="Diffuse" exposed_name="OpticalModelDiffuse"
                      panel_visibility="advanced" />
            <Property name="Specular" exposed_name="OpticalModelSpecular"
                      panel_visibility="advanced" />
            <Property name="SpecularPower" exposed_name="OpticalModelSpecularPower"
                      panel_visibility="advanced" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Optical Model Volume" />
              <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                       property="OpticalModel" values="3 4 6" />
              <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                       property="OpticalModelShade" value="1" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
      <!-- The surface representation's settings, which do nothing on a volume, hidden for
           "Optical Model Volume" as ParaView hides some of them for "Volume". pqProxyWidget
           takes a property's decorators from the last group that lists it: these groups
           (same labels, so the panel looks the same for the other representations) come
           after the base proxy's and keep its rule for the other representations (Styling
           and Lighting hidden for Volume, the others shown). The lighting coefficients this
           mapper honours are in the "Scattering" groups above. Checked by
           Testing/Python/TestPluginPanel.py, which also compares every other
           representation's panel with ParaView's own. -->
      <PropertyGroup label="Styling">
        <Property name="Opacity" />
        <Property name="PointSize" />
        <Property name="LineWidth" />
        <Property name="RenderLinesAsTubes" />
        <Property name="RenderPointsAsSpheres" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Volume" inverse="1" />
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Lighting">
        <Property name="Interpolation" />
        <Property name="Specular" />
        <Property name="SpecularColor" />
        <Property name="SpecularPower" />
        <Property name="Luminosity" />
        <Property name="Ambient" />
        <Property name="Diffuse" />
        <Property name="Roughness" />
        <Property name="Metallic" />
        <Property name="EdgeTint" />
        <Property name="Anisotropy" />
        <Property name="AnisotropyRotation" />
        <Property name="BaseIOR" />
        <Property name="CoatStrength" />
        <Property name="CoatIOR" />
        <Property name="CoatRoughness" />
        <Property name="CoatColor" />
        <Property name="SelectTCoordArray" />
        <Property name="SelectNormalArray" />
        <Property name="SelectTangentArray" />
        <Property name="Texture" />
        <Property name="RepeatTextures" />
        <Property name="InterpolateTextures" />
        <Property name="SeamlessU" />
        <Property name="SeamlessV" />
        <Property name="UseMipmapTextures" />
        <Property name="ShowTexturesOnBackface" />
        <Property name="BaseColorTexture" />
        <Property name="NormalTexture" />
        <Property name="NormalScale" />
        <Property name="CoatNormalTexture" />
        <Property name="CoatNormalScale" />
        <Property name="MaterialTexture" />
        <Property name="OcclusionStrength" />
        <Property name="AnisotropyTexture" />
        <Property name="EmissiveTexture" />
        <Property name="EmissiveFactor" />
        <Property name="FlipTextures" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Volume" inverse="1" />
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Scalar Coloring">
        <Property name="InterpolateScalarsBeforeMapping" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Edge Styling">
        <Property name="EdgeColor" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Backface Styling">
        <Property name="BackfaceRepresentation" />
        <Property name="BackfaceAmbientColor" />
        <Property name="BackfaceDiffuseColor" />
        <Property name="BackfaceOpacity" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Transforming">
        <Property name="CoordinateShiftScaleMethod" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Miscellaneous">
        <Property name="Triangulate" />
        <Property name="UseShaderReplacements" />
        <Property name="ShaderReplacements" />
        <Property name="NonlinearSubdivisionLevel" />
        <Property name="BlockColorsDistinctValues" />
        <Property name="UseDataPartitions" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
      <PropertyGroup label="Ray Tracing" panel_visibility="advanced">
        <Property name="OSPRayUseScaleArray" />
        <Property name="OSPRayScaleArray" />
        <Property name="OSPRayScaleFunction" />
        <Property name="OSPRayMaterial" />
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="Representation" value="Optical Model Volume"
                                   inverse="1" />
        </Hints>
      </PropertyGroup>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
