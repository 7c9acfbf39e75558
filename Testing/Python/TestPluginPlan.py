"""pvpython test: the plan of the Auto optical model is visible in ParaView.

With the optical model Auto, the representation's information property
`OpticalModelPlan` holds the text of the mapper's plan for the last render
(vtkOpticalModelEffectPlan::GetDescription), and each new plan is written to the log
(vtkLogger, INFO), captured here in a file: the two must hold the same text, which must
name the model chosen and the target error set (0.001, then 0.1: a new plan, logged
once more). With another optical model the property is empty.

The panel's Plan field: the property is information-only (pqProxyWidget shows it
disabled, i.e. read-only) with the multi-line text widget hint, shown with Auto only;
pressing "Show Last Plan" does what ParaView's command button does (invoke the command,
then update the display's information properties), after which the property holds the
plan of the last render (the client-side mapper's, for a new target error), not the one
read before.

Usage: pvpython TestPluginPlan.py PLUGIN   (under xvfb-run)
"""

import os

from paraview.simple import LoadPlugin, Render
from vtkmodules.vtkCommonCore import vtkLogger

import panel_visibility
import plugin_testing as pt

SIZE = 64


def plan_property(display):
    display.UpdatePropertyInformation()
    return display.GetPropertyValue("OpticalModelPlan")


def press_show_last_plan(display):
    """What pqCommandPropertyWidget::buttonClicked does for the button."""
    display.SMProxy.InvokeCommand("ShowOpticalModelPlan")
    display.SMProxy.UpdatePropertyInformation()


def check_panel_field(display, view):
    prop = display.SMProxy.GetProperty("OpticalModelPlan")
    widget = prop.GetHints().FindNestedElementByName("Widget") if prop.GetHints() else None
    pt.check(prop.GetInformationOnly() == 1 and widget is not None
             and widget.GetAttribute("type") == "multi_line",
             "the Plan field is information-only (read-only) and multi-line")
    shown = panel_visibility.visible_properties(display.SMProxy)
    pt.check("OpticalModelPlan" in shown and "ShowOpticalModelPlan" in shown,
             "with Auto the panel shows the Plan field and the Show Last Plan button")
    display.TargetError = 0.02  # another plan after this render
    Render(view)
    before = display.GetPropertyValue("OpticalModelPlan")  # not refreshed yet
    press_show_last_plan(display)
    text = display.GetPropertyValue("OpticalModelPlan")
    import volumeoptics  # noqa: F401 (the wrapped mapper's plan)
    mapper = display.GetClientSideObject().GetActiveRepresentation().GetActor().GetMapper()
    pt.check("target error 0.02:" in text and text == mapper.GetLastPlan().GetDescription()
             and text != before,
             "Show Last Plan: the field holds the last render's plan (%r)" % text[:60])
    display.OpticalModel = "Emission and Absorption"
    Render(view)
    press_show_last_plan(display)
    shown = panel_visibility.visible_properties(display.SMProxy)
    pt.check("OpticalModelPlan" not in shown and "ShowOpticalModelPlan" not in shown
             and display.GetPropertyValue("OpticalModelPlan") == "",
             "without Auto the field and button are hidden and the plan is empty")


def main():
    plugin = pt.plugin_path()
    x_connection = pt.hold_x_connection()  # noqa: F841 (kept open until exit)
    LoadPlugin(plugin, remote=False, ns=globals())
    log = os.path.join(pt.TEMP_DIR, "plan.log")
    vtkLogger.LogToFile(log, vtkLogger.TRUNCATE, vtkLogger.VERBOSITY_INFO)
    view = pt.render_view(SIZE)
    _, display = pt.wavelet_scene(view)
    pt.front_camera(view)

    display.OpticalModel = "Emission and Absorption"
    Render(view)
    pt.check(plan_property(display) == "", "not Auto: OpticalModelPlan is empty (got %r)"
             % plan_property(display)[:80])

    display.OpticalModel = "Auto"
    Render(view)
    text = plan_property(display)
    pt.check(text.startswith("model: ") and "target error 0.001:" in text,
             "Auto: OpticalModelPlan names the model and the target error 0.001 (%r)"
             % text[:60])
    with open(log) as f:
        logged = f.read()
    pt.check("Auto's plan" in logged and text != "" and all(
        line in logged for line in text.splitlines()),
        "Auto: the log holds the same plan, line by line")
    pt.check(logged.count("Auto's plan") == 1, "the plan is logged once for one render (%d)"
             % logged.count("Auto's plan"))
    Render(view)  # the same scene: the same plan, not logged again
    with open(log) as f:
        again = f.read().count("Auto's plan")
    pt.check(again == 1, "an unchanged plan is not logged again (%d entries)" % again)
    display.TargetError = 0.1  # a looser target: another plan, logged
    Render(view)
    changed = plan_property(display)
    with open(log) as f:
        after = f.read().count("Auto's plan")
    pt.check("target error 0.1:" in changed and after == 2,
             "a new target error gives a new plan, logged (%d entries)" % after)
    check_panel_field(display, view)
    vtkLogger.EndLogToFile(log)
    pt.finish()


if __name__ == "__main__":
    main()
