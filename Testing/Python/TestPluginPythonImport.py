"""pvpython test: `import volumeoptics` works after LoadPlugin, without PYTHONPATH.

The plugin embeds the package's __init__.py, which finds the compiled module next to
the plugin's library. The test (run with PYTHONPATH cleared) checks that the import
fails before the plugin is loaded, works after it, that each wrapped class can be
instantiated, and that the package's docstring names every class it exports.

Usage: pvpython TestPluginPythonImport.py PLUGIN
"""

import os

from paraview.simple import LoadPlugin

import plugin_testing as pt


def main():
    plugin = pt.plugin_path()
    pt.check(not os.environ.get("PYTHONPATH"), "PYTHONPATH is empty (got %r)"
             % os.environ.get("PYTHONPATH"))
    try:
        import volumeoptics  # noqa: F401
        imported_before = True
    except ImportError:
        imported_before = False
    pt.check(not imported_before, "volumeoptics is not importable before LoadPlugin")
    LoadPlugin(plugin, remote=False, ns=globals())
    import volumeoptics
    classes = sorted(n for n in dir(volumeoptics) if n.startswith("vtk"))
    pt.check(len(classes) >= 4, "volumeoptics exports the module's classes: %s" % classes)
    for name in classes:
        pt.check(name in (volumeoptics.__doc__ or ""), "the docstring names %s" % name)
        instance = getattr(volumeoptics, name)()
        pt.check(instance.GetClassName() == name, "%s() creates a %s" % (name, name))
    pt.finish()


if __name__ == "__main__":
    main()
