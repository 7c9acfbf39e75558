add_subdirectory(Kernel)

set(classes
  vtkLevoyClassifier
  vtkLevoyShader
  vtkOpticalModelRayCaster
  vtkOpticalModelVolumeMapper)

vtk_module_add_module(VolumeOptics::VolumeOptics
  CLASSES ${classes}
  SOURCES vtkOpticalModelRenderCore.cxx
  PRIVATE_HEADERS vtkLevoyInternals.h vtkOpticalModelRenderCore.h vtkVolumeOpticsInternals.h)
vtk_module_sources(VolumeOptics::VolumeOptics
  PRIVATE $<TARGET_OBJECTS:VolumeOpticsKernelObjects>)
vtk_module_include(VolumeOptics::VolumeOptics
  PRIVATE "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/Kernel>")
