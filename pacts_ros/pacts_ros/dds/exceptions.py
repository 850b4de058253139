"""rclpy.exceptions: the error types node code catches."""


class NotInitializedException(Exception):
    def __init__(self, what: str = "rclpy.init() has not been called") -> None:
        super().__init__(what)


class NameValidationException(ValueError):
    """A topic, service, node or namespace name that ROS 2 would reject."""


class InvalidNodeNameException(NameValidationException):
    pass


class InvalidNamespaceException(NameValidationException):
    pass


class InvalidTopicNameException(NameValidationException):
    pass


class InvalidServiceNameException(NameValidationException):
    pass


class ParameterException(Exception):
    pass


class ParameterNotDeclaredException(ParameterException):
    def __init__(self, name: str) -> None:
        super().__init__(f"parameter {name!r} has not been declared")


class ParameterAlreadyDeclaredException(ParameterException):
    def __init__(self, name: str) -> None:
        super().__init__(f"parameter {name!r} has already been declared")


class InvalidParameterTypeException(ParameterException):
    def __init__(self, name: str, value: object, expected: str, got: str) -> None:
        super().__init__(
            f"trying to set parameter {name!r} to {value!r} of type {got}, expecting type "
            f"{expected}"
        )


class InvalidParameterValueException(ParameterException):
    def __init__(self, name: str, value: object, reason: str) -> None:
        super().__init__(f"invalid value {value!r} for parameter {name!r}: {reason}")


class ParameterUninitializedException(ParameterException):
    def __init__(self, name: str) -> None:
        super().__init__(f"parameter {name!r} was declared without a value and has none")
