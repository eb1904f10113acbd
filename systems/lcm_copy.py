"""Fast copies of the robot interface's Python LCM messages.

Drake copies an AbstractValue holding a Python object with copy.deepcopy, which takes
about 0.1 ms for an lcmt_iiwa_command: three such copies per control tick are a third
of a 1 kHz period. These messages hold only numbers, strings and lists of numbers, so a
copy of each field (the lists copied) is the same deep copy, some twenty times faster.
`install()` gives the message types that copy (once per process)."""

import drake


def _copier(cls):
    slots = tuple(cls.__slots__)

    def deepcopy(self, memo=None):
        other = cls.__new__(cls)
        for name in slots:
            value = getattr(self, name)
            setattr(other, name, list(value) if isinstance(value, list) else value)
        return other
    return deepcopy


def install():
    for cls in (drake.lcmt_iiwa_command, drake.lcmt_header, drake.lcmt_iiwa_status):
        if "__deepcopy__" not in cls.__dict__:
            cls.__deepcopy__ = _copier(cls)
