"""ROS parameters from the typed settings: a node declares every field of its settings class (name,
type, default, description with unit) and reads them back as one validated settings object.

Parameters marked ``dynamic`` may change while the node runs (``ros2 param set``), through the node's
``on_change`` callback; a change to any other is refused while the node is configured (it takes effect
at the next configure).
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


def _declare(node, param) -> None:
    kind = _ros_type(param)
    descriptor = ParameterDescriptor(description=describe_parameter(param), type=kind)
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


def _all_parameters(node, cls) -> list:
    """The parameters of ``cls`` with the camera rig's mounts for the cameras the node holds now, each
    declared on ``node`` if it was not yet."""
    full = parameters(cls)
    for _ in range(2):  # the base parameters; then, once ``cameras`` is known, the rig's mounts
        for p in full:
            if not node.has_parameter(p.name):
                _declare(node, p)
        rig = [p for p in full if p.name == "cameras"]
        if not rig:
            break
        full = parameters(cls, cameras=list(_value(node, rig[0])))
    return full


def read_settings(node, cls):
    """The settings ``cls`` the node's parameters give now; SettingsError when a value is unusable."""
    return from_flat(cls, {p.name: _value(node, p) for p in _all_parameters(node, cls)})


def declare_settings(node, cls, on_change=None, configured=None) -> None:
    """Declare every parameter of settings ``cls`` on ``node``. While ``configured()`` is true a change to
    a parameter that is not dynamic is refused (it takes effect at configure), and a change to a dynamic
    one is validated and handed to ``on_change(settings)``; without ``on_change`` none is dynamic."""
    _all_parameters(node, cls)
    dynamic = {p.name for p in parameters(cls) if p.dynamic} if on_change is not None else set()

    def on_set(changes) -> SetParametersResult:
        if configured is None or not configured():
            return SetParametersResult(successful=True)  # read at the next configure
        held = [c.name for c in changes if c.name not in dynamic]
        if held:
            return SetParametersResult(successful=False, reason=f"{held[0]} takes effect at configure: deactivate "
                                                                 "and clean up the node first")
        try:
            candidate = replace_flat(read_settings(node, cls), {c.name: c.value for c in changes})
        except SettingsError as err:
            return SetParametersResult(successful=False, reason=str(err))
        on_change(candidate)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
