"""TolerantSerializer (guard/serializer.py): bytes that do not decode become an Undecodable."""

from drake import lcmt_iiwa_status
from pydrake.common.value import AbstractValue

from drake_brake.guard.serializer import TolerantSerializer, Undecodable


def test_a_message_decodes_as_drake_s_serializer_decodes_it():
    dut = TolerantSerializer(lcmt_iiwa_status)
    msg = lcmt_iiwa_status()
    msg.utime = 42
    value = dut.CreateDefaultValue()
    dut.Deserialize(msg.encode(), value)
    assert value.get_value().utime == 42


def test_bytes_that_do_not_decode_give_an_undecodable():
    dut = TolerantSerializer(lcmt_iiwa_status)
    value = AbstractValue.Make(lcmt_iiwa_status())
    dut.Deserialize(b"garbage", value)
    got = value.get_value()
    assert isinstance(got, Undecodable) and got.data == b"garbage" and "Decode" in got.error
    assert got.encode() == b"undecodable:garbage"
