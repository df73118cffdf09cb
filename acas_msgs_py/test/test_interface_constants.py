"""`colcon test` for the interface package: the built messages carry the constants the
nodes and the core rely on (the paper's action order, the invalid code, the senses)."""
from acas_msgs_py.msg import Advisory, AircraftState, AircraftStateArray, EncounterStatus


def test_advisory_constants_follow_the_paper_order():
    names = ("RIGHT_20", "RIGHT_10", "STRAIGHT", "LEFT_10", "LEFT_20", "COC")
    assert [getattr(Advisory, n) for n in names] == list(range(6))
    assert Advisory.NUM_ADVISORIES == 6 and Advisory.INVALID == 255
    assert (Advisory.SENSE_LEFT, Advisory.SENSE_RIGHT, Advisory.SENSE_NONE) == (1, -1, 0)
    assert len(Advisory().q_values) == 6


def test_message_fields():
    assert AircraftState.get_fields_and_field_types()["position"] == "geometry_msgs/Point"
    assert AircraftStateArray.get_fields_and_field_types()["states"] == "sequence<acas_msgs_py/AircraftState>"
    assert EncounterStatus.get_fields_and_field_types()["intruders"] == "sequence<acas_msgs_py/IntruderSeparation>"
