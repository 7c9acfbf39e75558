# pvpython tests of the ParaView plugin and of the Python wrapping (Plugin/).
#
# Entered from Testing/CMakeLists.txt when VOLUMEOPTICS_BUILD_PLUGIN is on. That happens
# before the top level enters Plugin/, so the plugin's targets are not defined yet:
# everything about them goes through generator expressions, evaluated at generate time.
#
# The tests that render need an X display; scripts/test.sh runs ctest under
# xvfb-run -a -s "-screen 0 1024x768x24" (pvpython --force-offscreen-rendering
# without a display crashes on ParaView 5.11).

if (TARGET ParaView::pvpython)
  set(volumeoptics_pvpython "$<TARGET_FILE:ParaView::pvpython>")
else ()
  find_program(VOLUMEOPTICS_PVPYTHON NAMES pvpython DOC "ParaView's pvpython")
  if (NOT VOLUMEOPTICS_PVPYTHON)
    message(WARNING "VolumeOptics: pvpython not found; the plugin's Python tests are off")
    return ()
  endif ()
  set(volumeoptics_pvpython "${VOLUMEOPTICS_PVPYTHON}")
endif ()

# The `volumeoptics` package is built by Plugin/CMakeLists.txt as the target
# VolumeOpticsPython (unless VOLUMEOPTICS_WRAP_PYTHON is off); its module lies in
# <site-packages>/volumeoptics/.
set(volumeoptics_has_python "$<TARGET_EXISTS:VolumeOpticsPython>")
set(volumeoptics_pythonpath
  "$<${volumeoptics_has_python}:$<TARGET_FILE_DIR:VolumeOpticsPython>/..>")

add_test(NAME VolumeOptics.Python.OpticalModelPlugin
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestOpticalModelPlugin.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
add_test(NAME VolumeOptics.Python.Wrapping
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestVolumeOpticsPython.py")

set_tests_properties(
  VolumeOptics.Python.OpticalModelPlugin
  VolumeOptics.Python.Wrapping
  PROPERTIES
    ENVIRONMENT "PYTHONPATH=${volumeoptics_pythonpath};VOLUMEOPTICS_EXPECT_PYTHON=${volumeoptics_has_python}"
    LABELS "Python;Plugin"
    SKIP_RETURN_CODE 125
    TIMEOUT 300)
set_tests_properties(VolumeOptics.Python.OpticalModelPlugin
  PROPERTIES
    LABELS "Python;Plugin;Rendering")

# A pvserver started by the test on a free port renders what a built-in session renders.
add_test(NAME VolumeOptics.Python.PluginClientServer
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginClientServer.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
set_tests_properties(VolumeOptics.Python.PluginClientServer
  PROPERTIES
    LABELS "Python;Plugin;Rendering"
    SKIP_RETURN_CODE 125
    TIMEOUT 300)

# The "Optical Model" panel group: every property reaches the mapper.
add_test(NAME VolumeOptics.Python.PluginPanel
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginPanel.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
# mpiexec -n 1, 2, 3 pvbatch: every optical model composites to the 1-rank image.
add_test(NAME VolumeOptics.Python.PluginParallel
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginParallel.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
# The Levoy filters: same arrays as the module's classes, renderable with the representation.
add_test(NAME VolumeOptics.Python.PluginFilters
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginFilters.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
# Cell data, vector arrays by magnitude and component, Use Separate Opacity Array.
add_test(NAME VolumeOptics.Python.PluginInputs
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginInputs.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
# A translucent sphere behind and in front of the volume under ParaView's depth peeling.
add_test(NAME VolumeOptics.Python.PluginTranslucent
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginTranslucent.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
# Auto's plan: the representation's OpticalModelPlan information property and the log.
add_test(NAME VolumeOptics.Python.PluginPlan
  COMMAND "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginPlan.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
set_tests_properties(VolumeOptics.Python.PluginPanel VolumeOptics.Python.PluginParallel
  VolumeOptics.Python.PluginPlan
  VolumeOptics.Python.PluginFilters VolumeOptics.Python.PluginInputs
  VolumeOptics.Python.PluginTranslucent
  PROPERTIES
    ENVIRONMENT "PYTHONPATH=${volumeoptics_pythonpath}"
    LABELS "Python;Plugin;Rendering"
    SKIP_RETURN_CODE 125
    TIMEOUT 300)

# The two tests that start MPI jobs (pvserver; mpiexec -n 2, 3 pvbatch) never run side by
# side: once in a session both failed together under ctest -j2 (not reproduced since).
set_tests_properties(VolumeOptics.Python.PluginClientServer VolumeOptics.Python.PluginParallel
  PROPERTIES RESOURCE_LOCK volumeoptics_mpi_jobs)

# `import volumeoptics` after LoadPlugin with PYTHONPATH cleared.
add_test(NAME VolumeOptics.Python.PluginPythonImport
  COMMAND "${CMAKE_COMMAND}" -E env --unset=PYTHONPATH "${volumeoptics_pvpython}"
          "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginPythonImport.py"
          "$<TARGET_FILE:VolumeOpticsPlugin>")
set_tests_properties(VolumeOptics.Python.PluginPythonImport
  PROPERTIES
    LABELS "Python;Plugin"
    TIMEOUT 120)
