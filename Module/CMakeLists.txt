add_subdirectory(Kernel)

set(classes
  vtkLevoyClassifier
  vtkLevoyShader
  vtkOpenDXReader
  vtkOpticalModelEffectPlan
  vtkOpticalModelRayCaster
  vtkOpticalModelVolumeMapper
  vtkTornadoSource)

# The kernel's objects go in through SOURCES (vtk_module_sources exists only from VTK 9.2).
vtk_module_add_module(VolumeOptics::VolumeOptics
  CLASSES ${classes}
  SOURCES vtkOpticalModelRenderCore.cxx vtkOpticalModelSceneOptions.cxx $<TARGET_OBJECTS:VolumeOpticsKernelObjects>
  PRIVATE_HEADERS vtkLevoyInternals.h vtkOpticalModelRenderCore.h vtkOpticalModelSceneOptions.h
    vtkVolumeOpticsInternals.h)
vtk_module_include(VolumeOptics::VolumeOptics
  PRIVATE "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/Kernel>")
