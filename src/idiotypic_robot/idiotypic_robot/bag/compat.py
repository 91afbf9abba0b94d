"""Messages recorded under an older definition of their type, brought to today's.

A bag keeps every type's full definition (its schema), so it always decodes with its own
definition; but when one of our interfaces changed since (idiotypic_interfaces 0.2.0 added
`idiotope_mode` and `idiotope` to ArbiterState), the recorded CDR bytes no longer match the
type the installed packages publish and subscribe to. `transcoder` gives, for such a channel,
the function that decodes the old bytes with the bag's definition and encodes them with
today's: fields the old definition lacks take their defaults (empty string, zeros), fields it
had are kept. A channel whose definition is today's needs nothing (None): its bytes pass
unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

from idiotypic_robot.bag.msgdefs import full_definition

ROS2MSG = "ros2msg"


@cache
def decoder_for(type_name: str, schema_text: str) -> Callable[[bytes], Any]:
    """CDR bytes -> message object, from a full ros2msg definition (a bag's or today's)."""
    from mcap_ros2._dynamic import generate_dynamic

    return generate_dynamic(type_name, schema_text)[type_name]


@cache
def encoder_for(type_name: str, schema_text: str) -> Callable[[Any], bytes]:
    """message object or dict -> CDR bytes, from a full ros2msg definition."""
    from mcap_ros2._dynamic import serialize_dynamic

    return serialize_dynamic(type_name, schema_text)[type_name]


def transcoder(type_name: str, schema_encoding: str, schema_text: str,
               ) -> Callable[[bytes], bytes] | None:
    """Old CDR -> today's CDR for a channel recorded with definition `schema_text`; None when
    the definition is today's (or either side is not a ros2msg definition we can read)."""
    current = full_definition(type_name)
    if (schema_encoding != ROS2MSG or current.encoding != ROS2MSG or not schema_text
            or schema_text == current.text):
        return None
    decode = decoder_for(type_name, schema_text)
    encode = encoder_for(type_name, current.text)
    return lambda data: encode(decode(data))
