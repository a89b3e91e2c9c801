"""The ROS ParameterDescriptor of each parameter Spec (parameters.py): type, range, meaning."""

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)

TYPES = {bool: ParameterType.PARAMETER_BOOL, float: ParameterType.PARAMETER_DOUBLE,
         str: ParameterType.PARAMETER_STRING, int: ParameterType.PARAMETER_INTEGER,
         list: ParameterType.PARAMETER_STRING_ARRAY}


def descriptor(spec):
    """Build the ROS ParameterDescriptor of a Spec."""
    result = ParameterDescriptor(name=spec.name, type=TYPES[type(spec.default)],
                                 description=spec.description, read_only=spec.read_only)
    if isinstance(spec.default, int) and not isinstance(spec.default, bool):
        result.integer_range = [IntegerRange(from_value=spec.low, to_value=spec.high)]
    elif spec.low is not None:
        result.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                          to_value=float(spec.high))]
    if spec.choices:
        result.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    elif isinstance(spec.default, str):
        result.additional_constraints = f'at most {spec.max_length} characters'
    elif isinstance(spec.default, list):
        result.additional_constraints = f'{len(spec.default)} distinct names'
    return result


def declare_all(node, specs):
    """Declare every Spec on `node` with its default and descriptor."""
    for spec in specs:
        node.declare_parameter(spec.name, spec.default, descriptor(spec))
