"""Exception tree of the rig.

Every message says what was expected and what came, so that a user reading a log
line knows what to fix without opening the code.
"""


class HilError(Exception):
    """Base class of every error the rig raises on purpose."""


class WireError(HilError):
    """A message on the bus does not follow the wire contract."""


class WrongSizeError(WireError):
    """A message's length is not the one its layout defines."""


class WrongVersionError(WireError):
    """A message was written for another version of the wire contract."""


class WrongMessageError(WireError):
    """A message's magic or type is not the one expected on that key."""


class FieldOutOfRangeError(WireError):
    """A field holds a value its type or meaning does not allow."""


class ConfigError(HilError):
    """A configuration value or scenario file is invalid."""


class FaultRequestError(ConfigError):
    """A fault-injection request is malformed, out of range or sent to the wrong process."""


class BringUpError(HilError):
    """The master could not bring the bus to Operation enabled."""


class RigTimeoutError(HilError):
    """A blocking wait ran out of time."""
