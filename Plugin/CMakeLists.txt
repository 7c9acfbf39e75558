# The ParaView plugin VolumeOpticsPlugin and the Python wrapping of VolumeOptics.
#
# Entered from the top-level CMakeLists.txt after VolumeOptics::VolumeOptics is built
# and ParaView (with its VTK) has been found.
#
# paraview_plugin_build() enters the directory of each paraview.plugin file with
# add_subdirectory(), at the same relative path under CMAKE_BINARY_DIR. The plugin
# therefore lives one level down, in VolumeOpticsPlugin/: a paraview.plugin here,
# next to this file, would make paraview_plugin_build() re-enter this directory and
# collide with its binary directory ("binary directory ... already used").

# The plugin's VTK module (VolumeOpticsPlugin/Representation/vtk.module) is hidden by
# its CONDITION unless this is set, so that VTK's recursive vtk.module search in a
# remote-module build of VolumeOptics never picks it up.
set(VOLUMEOPTICS_BUILDING_PARAVIEW_PLUGIN ON)

set(volumeoptics_paraview_plugin_subdir
  "paraview-${ParaView_VERSION_MAJOR}.${ParaView_VERSION_MINOR}/plugins")

paraview_plugin_scan(
  PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/VolumeOpticsPlugin/paraview.plugin"
  PROVIDES_PLUGINS volumeoptics_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)

paraview_plugin_build(
  PLUGINS ${volumeoptics_plugins}
  LIBRARY_SUBDIRECTORY "${volumeoptics_paraview_plugin_subdir}"
  PLUGINS_FILE_NAME "VolumeOptics.plugins.xml"
  HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/VolumeOptics"
  INSTALL_HEADERS OFF
  DISABLE_XML_DOCUMENTATION ON)

# Tests find the plugin as $<TARGET_FILE:VolumeOpticsPlugin>.

# Python wrapping of VolumeOptics::VolumeOptics against ParaView's VTK: the package
# `volumeoptics` (from volumeoptics import vtkOpticalModelVolumeMapper). The plugin
# embeds the package's __init__.py (PYTHON_MODULES), which finds the compiled module
# relative to the plugin's library: `import volumeoptics` works after LoadPlugin.
option(VOLUMEOPTICS_WRAP_PYTHON "Wrap the VolumeOptics module for ParaView's Python" ON)
if (VOLUMEOPTICS_WRAP_PYTHON AND TARGET VTK::WrapPython AND TARGET VTK::Python)
  vtk_module_python_default_destination(volumeoptics_python_destination)
  vtk_module_wrap_python(
    MODULES VolumeOptics::VolumeOptics
    TARGET VolumeOptics::PythonModules
    PYTHON_PACKAGE volumeoptics
    MODULE_DESTINATION "${volumeoptics_python_destination}"
    LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    BUILD_STATIC OFF
    INSTALL_HEADERS OFF
    WRAPPED_MODULES volumeoptics_python_wrapped)

  set(volumeoptics_python_package_dir
    "${CMAKE_BINARY_DIR}/${volumeoptics_python_destination}/volumeoptics")
  configure_file(VolumeOpticsPlugin/volumeoptics/__init__.py
    "${volumeoptics_python_package_dir}/__init__.py" COPYONLY)
  install(FILES "${volumeoptics_python_package_dir}/__init__.py"
    DESTINATION "${volumeoptics_python_destination}/volumeoptics"
    COMPONENT python)

  # For tests: the directory to put on PYTHONPATH.
  set_property(GLOBAL PROPERTY VOLUMEOPTICS_PYTHONPATH
    "${CMAKE_BINARY_DIR}/${volumeoptics_python_destination}")
  message(STATUS "VolumeOptics: Python package volumeoptics in "
    "${CMAKE_BINARY_DIR}/${volumeoptics_python_destination}")
endif ()
