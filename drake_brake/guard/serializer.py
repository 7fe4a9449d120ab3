"""What the guard's subscribers hold when a message's bytes do not decode: a record of it, so
that the monitor brakes on it, instead of an exception that would end the guard unbraked."""

from __future__ import annotations

import dataclasses

from pydrake.systems.lcm import PySerializer

from drake_brake.systems.failsafe import SAFETY_ERRORS


@dataclasses.dataclass(frozen=True)
class Undecodable:
    """Bytes on a channel that are not a message of its type."""

    data: bytes
    error: str

    def encode(self) -> bytes:
        """Its own bytes, marked: the same bytes again are not a new message (as for a
        decoded one), and never equal a real message's."""
        return b"undecodable:" + self.data


class TolerantSerializer(PySerializer):
    """Drake's PySerializer, except that bytes that do not decode give an Undecodable."""

    def Deserialize(self, buffer, abstract_value):
        try:
            super().Deserialize(buffer, abstract_value)
        except SAFETY_ERRORS as e:
            abstract_value.set_value(Undecodable(data=bytes(buffer), error=f"{e}"))
