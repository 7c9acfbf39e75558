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
        and opacity transfer functions, the scalar opacity unit distance and the
        interpolation type are those of the Volume representation. Shading, gradient
        opacity, blend modes other than composite, cropping and 2D transfer functions
        are not supported by this mapper and are ignored.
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
        </EnumerationDomain>
        <Documentation>
          How the medium interacts with light along each ray. Emission Only: the medium
          glows with colour times opacity per scalar opacity unit distance and absorbs
          nothing (additive). Absorption Only: the medium attenuates the background by its
          opacity and the colour transfer function is ignored (an X-ray). Emission and
          Absorption: the colour transfer function is the radiance of the medium and the
          opacity transfer function its extinction (the usual composite volume rendering).
        </Documentation>
      </IntVectorProperty>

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
          <PropertyGroup label="Optical Model">
            <Property name="OpticalModel" />
            <Property name="SampleDistance" />
            <Property name="CompositingOrder" />
            <Property name="EarlyTerminationError" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Optical Model Volume" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
