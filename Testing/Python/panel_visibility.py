"""Which properties ParaView 5.11's Properties panel shows for a display proxy.

The Qt panel (pqProxyWidget) is not reachable from pvpython, so this module applies the
rules it applies, to the server-manager proxy and the XML hints the panel reads:

- a proxy property without a proxy-list domain (an input, a transfer function) gets no
  widget of its own; a property marked internal, or with a panel visibility other than "default" or
  "advanced" (e.g. "never"), gets no widget;
- a property belongs to the *last* property group that lists it (pqProxyWidget fills a
  property -> group map in group order, later groups overwriting earlier ones); a group
  whose own panel visibility is not "default"/"advanced" hides its properties;
- "advanced" is "default" where panel_visibility_default_for_representation names the
  current representation;
- the visibility decorators of the property's hints and of its group's hints must all
  allow it: GenericDecorator (mode="visibility": the named property's value equals one of
  `value`/`values`, negated by inverse="1") and CompositeDecorator (and/or/not expressions
  of decorators). Decorators that act on the enabled state only do not hide anything.

visible_properties(proxy) returns {name: "default" | "advanced"} for the proxy's current
values (e.g. its Representation). Decorator types this module does not know are reported
by unknown_decorators(proxy), so that a test can fail instead of guessing.
"""

from paraview import servermanager

PANEL_LEVELS = ("default", "advanced")


def _property_value(proxy, name, index):
    prop = proxy.GetProperty(name)
    if prop is None:
        return None
    helper = servermanager.vtkSMPropertyHelper(proxy, name)
    if helper.GetNumberOfElements() <= index:
        return None
    if prop.IsA("vtkSMProxyProperty"):
        value = helper.GetAsProxy(index)
        return value.GetXMLName() if value else "null"
    return str(helper.GetAsVariant(index).ToString())


def _decorators(hints):
    """The PropertyWidgetDecorator elements directly inside `hints`."""
    found = []
    if hints is None:
        return found
    for i in range(hints.GetNumberOfNestedElements()):
        child = hints.GetNestedElement(i)
        if child.GetName() == "PropertyWidgetDecorator":
            found.append(child)
    return found


class _Unknown(Exception):
    pass


def _generic_allows(proxy, element):
    if element.GetAttribute("mode") != "visibility":
        return True  # enabled-state decorators do not hide
    name = element.GetAttribute("property")
    if name is None or proxy.GetProperty(name) is None:
        return True  # pqGenericPropertyWidgetDecorator silently ignores it
    if element.GetAttribute("number_of_components") is not None:
        raise _Unknown("GenericDecorator number_of_components")
    index = int(element.GetAttribute("index") or 0)
    values = element.GetAttribute("value")
    values = [values] if values is not None else (element.GetAttribute("values") or "").split()
    matched = _property_value(proxy, name, index) in values
    return (not matched) if element.GetAttribute("inverse") == "1" else matched


def _expression_allows(proxy, element):
    kind = element.GetAttribute("type")
    results = []
    for i in range(element.GetNumberOfNestedElements()):
        child = element.GetNestedElement(i)
        if child.GetName() == "Expression":
            results.append(_expression_allows(proxy, child))
        elif child.GetName() == "PropertyWidgetDecorator":
            results.append(_decorator_allows(proxy, child))
    if kind == "and":
        return all(results)
    if kind == "or":
        return any(results)
    if kind == "not" and len(results) == 1:
        return not results[0]
    raise _Unknown("CompositeDecorator expression %r" % kind)


def _decorator_allows(proxy, element):
    kind = element.GetAttribute("type")
    if kind == "GenericDecorator":
        return _generic_allows(proxy, element)
    if kind == "CompositeDecorator":
        for i in range(element.GetNumberOfNestedElements()):
            child = element.GetNestedElement(i)
            if child.GetName() == "Expression":
                return _expression_allows(proxy, child)
        return True
    if kind == "ShowWidgetDecorator":
        return _bool_property_allows(proxy, element)
    if kind == "OSPRayHidingDecorator":
        return _HAS_RAY_TRACING  # hidden where ParaView is built without ray tracing
    if kind == "MultiComponentsDecorator":
        info = proxy.GetArrayInformationForColorArray() \
            if hasattr(proxy, "GetArrayInformationForColorArray") else None
        components = [int(c) for c in (element.GetAttribute("components") or "").split()]
        return info is None or info.GetNumberOfComponents() in components
    if kind in ("EnableWidgetDecorator", "CTHArraySelectionDecorator"):
        return True  # act on the enabled state only
    raise _Unknown(kind)


def _bool_property_allows(proxy, element):
    """pqShowWidgetDecorator: shown while the named property is true (boolean) or false
    (boolean_invert)."""
    for i in range(element.GetNumberOfNestedElements()):
        child = element.GetNestedElement(i)
        if child.GetName() != "Property" or child.GetAttribute("name") is None:
            continue
        name = child.GetAttribute("name")
        if proxy.GetProperty(name) is None:
            return True
        function = child.GetAttribute("function") or "boolean"
        value = servermanager.vtkSMPropertyHelper(proxy, name).GetAsInt(
            int(child.GetAttribute("index") or 0)) != 0
        if function == "boolean":
            return value
        if function == "boolean_invert":
            return not value
        raise _Unknown("ShowWidgetDecorator function %r" % function)
    return True


def _has_ray_tracing():
    try:
        import vtkmodules.vtkRenderingRayTracing  # noqa: F401
        return True
    except ImportError:
        return False


_HAS_RAY_TRACING = _has_ray_tracing()


def _groups_of(proxy):
    """property object -> the last group listing it (pqProxyWidget's map)."""
    groups = {}
    for g in range(proxy.GetNumberOfPropertyGroups()):
        group = proxy.GetPropertyGroup(g)
        for p in range(group.GetNumberOfProperties()):
            prop = group.GetProperty(p)
            if prop is not None:
                groups[prop.__this__] = group
    return groups


def _has_widget(prop):
    """pqProxyWidget::createWidgetForProperty: a proxy property gets a widget only with a
    proxy-list domain or the SelectionInput hint (inputs, transfer functions: none)."""
    if not prop.IsA("vtkSMProxyProperty"):
        return True
    hints = prop.GetHints()
    if hints is not None and hints.FindNestedElementByName("SelectionInput") is not None:
        return True
    it = prop.NewDomainIterator()
    it.Begin()
    while not it.IsAtEnd():
        if it.GetDomain().IsA("vtkSMProxyListDomain"):
            return True
        it.Next()
    return False


def _walk(proxy):
    """(name, property, group, decorator elements) for every property with a widget level."""
    groups = _groups_of(proxy)
    it = proxy.NewPropertyIterator()
    it.Begin()
    while not it.IsAtEnd():
        name, prop = it.GetKey(), it.GetProperty()
        it.Next()
        if prop is None or prop.GetIsInternal():
            continue
        if not _has_widget(prop):
            continue
        level = prop.GetPanelVisibility()
        if level not in PANEL_LEVELS:
            continue
        group = groups.get(prop.__this__)
        if group is not None and group.GetPanelVisibility() not in PANEL_LEVELS:
            continue
        decorators = _decorators(prop.GetHints())
        if group is not None:
            decorators += _decorators(group.GetHints())
            if group.GetPanelWidget() and group.GetPanelVisibility() == "advanced":
                level = "advanced"  # a custom group widget takes the group's level
        shown_for = prop.GetPanelVisibilityDefaultForRepresentation()
        if shown_for and proxy.GetProperty("Representation") is not None and \
                _property_value(proxy, "Representation", 0).lower() == shown_for.lower():
            level = "default"
        yield name, prop, level, decorators


def _decide(proxy, decorators):
    """(allowed, unknown decorator or None): hidden if any known decorator hides it."""
    unknown = None
    for d in decorators:
        try:
            if not _decorator_allows(proxy, d):
                return False, None
        except _Unknown as error:
            unknown = str(error)
    return True, unknown


def visible_properties(proxy):
    """{name: panel level} of the properties the panel shows for `proxy` as it is now
    (a property whose visibility depends on an unknown decorator counts as shown)."""
    visible = {}
    for name, _, level, decorators in _walk(proxy):
        if _decide(proxy, decorators)[0]:
            visible[name] = level
    return visible


def unknown_decorators(proxy):
    """{name: decorator} for shown properties whose visibility this module cannot decide."""
    unknown = {}
    for name, _, _, decorators in _walk(proxy):
        allowed, what = _decide(proxy, decorators)
        if allowed and what:
            unknown[name] = what
    return unknown
