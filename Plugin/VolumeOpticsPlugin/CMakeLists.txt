# Entered by paraview_plugin_build() in ../CMakeLists.txt.
paraview_add_plugin(VolumeOpticsPlugin
  VERSION "${PROJECT_VERSION}"
  # VolumeOptics::VolumeOptics for the client-server wrapping of the Levoy filters.
  MODULES VolumeOptics::OpticalModelRepresentation VolumeOptics::VolumeOptics
  MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  SERVER_MANAGER_XML VolumeOpticsRepresentation.xml VolumeOpticsFilters.xml
  # `import volumeoptics` after LoadPlugin (it finds the compiled module, see there).
  PYTHON_MODULES volumeoptics/__init__.py
  # A server without a client that has the plugin registers no proxies (the client would
  # abort on the unknown class): see VolumeOpticsPluginInitializer.h.
  SOURCES VolumeOpticsPluginInitializer.cxx VolumeOpticsPluginInitializer.h
  INITIALIZERS VolumeOpticsPluginInitialize
  EXTRA_INCLUDES VolumeOpticsPluginInitializer.h
  REQUIRED_ON_SERVER
  REQUIRED_ON_CLIENT
  XML_DOCUMENTATION OFF)
