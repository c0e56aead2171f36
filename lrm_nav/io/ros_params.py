"""ROS parameters from the typed settings: a node declares every field of its settings class (name,
type, default, description with unit) and reads them back as one validated settings object.

Parameters marked ``dynamic`` may change while the node runs (``ros2 param set``), through the node's
``on_change`` callback; the others are read-only once the node has started.
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter as RosParameter

from lrm_nav.core.settings import SettingsError, from_flat, parameters, replace_flat
from lrm_nav.core.settings import describe as describe_parameter

_ARRAY_TYPES = {float: ParameterType.PARAMETER_DOUBLE_ARRAY, int: ParameterType.PARAMETER_INTEGER_ARRAY,
                str: ParameterType.PARAMETER_STRING_ARRAY, bool: ParameterType.PARAMETER_BOOL_ARRAY}
_SCALAR_TYPES = {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
                 str: ParameterType.PARAMETER_STRING, bool: ParameterType.PARAMETER_BOOL}
_UNSET = {ParameterType.PARAMETER_DOUBLE_ARRAY: RosParameter.Type.DOUBLE_ARRAY,
          ParameterType.PARAMETER_INTEGER_ARRAY: RosParameter.Type.INTEGER_ARRAY,
          ParameterType.PARAMETER_STRING_ARRAY: RosParameter.Type.STRING_ARRAY,
          ParameterType.PARAMETER_BOOL_ARRAY: RosParameter.Type.BOOL_ARRAY}


def _ros_type(param) -> int:
    return _ARRAY_TYPES[param.item] if param.kind is tuple else _SCALAR_TYPES[param.kind]


def _declare(node, param, dynamic: bool) -> None:
    kind = _ros_type(param)
    descriptor = ParameterDescriptor(description=describe_parameter(param), type=kind, read_only=not dynamic)
    if param.kind is tuple and not param.default:
        # An empty list has no type of its own: declared typed and unset, read back as the default.
        node.declare_parameter(param.name, _UNSET[kind], descriptor)
    else:
        default = list(param.default) if param.kind is tuple else param.default
        node.declare_parameter(param.name, default, descriptor)


def _value(node, param):
    try:
        value = node.get_parameter(param.name).value
    except ParameterUninitializedException:
        return param.default
    return param.default if value is None else value


def declare_settings(node, cls, on_change=None):
    """Declare every parameter of settings ``cls`` on ``node`` and return the settings they give
    (SettingsError when a value is unusable). ``on_change(settings)`` is called with the new settings
    when a dynamic parameter is set at run time; without it every parameter is read-only."""
    declared = set()

    def declare_all(params):
        for p in params:
            if p.name not in declared:
                _declare(node, p, dynamic=on_change is not None and p.dynamic)
                declared.add(p.name)

    base = parameters(cls)
    declare_all(base)
    values = {p.name: _value(node, p) for p in base}
    # The camera rig's mounts are named by its cameras: declared once ``cameras`` is known.
    cameras = values.get("cameras") if any(p.name == "cameras" for p in base) else None
    if cameras is not None:
        full = parameters(cls, cameras=list(cameras))
        declare_all(full)
        values = {p.name: _value(node, p) for p in full}
    settings = from_flat(cls, values)
    if on_change is not None:
        state = {"settings": settings}
        dynamic = {p.name for p in parameters(cls) if p.dynamic}

        def on_set(changes) -> SetParametersResult:
            updates = {c.name: c.value for c in changes if c.name in dynamic}
            if not updates:
                return SetParametersResult(successful=True)
            try:
                candidate = replace_flat(state["settings"], updates)
            except SettingsError as err:
                return SetParametersResult(successful=False, reason=str(err))
            state["settings"] = candidate
            on_change(candidate)
            return SetParametersResult(successful=True)

        node.add_on_set_parameters_callback(on_set)
    return settings

