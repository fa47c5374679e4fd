"""A restarted node's own Fast DDS participant ID (uav_bringup.dds_participants)."""

import xml.etree.ElementTree as ET

import pytest

from uav_bringup.dds_participants import (MAX_PARTICIPANT_ID, PROFILES_VARIABLE, ParticipantIds,
                                          pinned_profile, respawn_environment)
from uav_bringup.launcher import FASTDDS_PROFILES

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def test_restarts_take_ids_past_the_first_start_each_once_then_round_again():
    ids = ParticipantIds(first_start=MAX_PARTICIPANT_ID - 2)
    assert [ids.next() for _ in range(5)] == [117, 118, 119, 117, 118]
    assert ParticipantIds(first_start=MAX_PARTICIPANT_ID + 1).next() is None


def test_the_pinned_profile_is_the_stack_profile_with_the_default_participants_id(tmp_path):
    out = pinned_profile(FASTDDS_PROFILES, 42, tmp_path / "p.xml")
    original, pinned = ET.parse(FASTDDS_PROFILES).getroot(), ET.parse(out).getroot()
    participant = pinned.find(f"{NS}profiles/{NS}participant")
    assert participant.get("is_default_profile") == "true"
    assert participant.find(f"{NS}rtps/{NS}participantID").text == "42"
    participant.find(f"{NS}rtps").remove(participant.find(f"{NS}rtps/{NS}participantID"))
    assert ET.tostring(pinned) == ET.tostring(original)   # nothing else changed
    with pytest.raises(ValueError, match="expected one <rtps>"):
        pinned_profile(out, 43, tmp_path / "again.xml")


def test_a_restart_is_pinned_only_where_the_children_use_the_stacks_profile(tmp_path):
    ids = ParticipantIds(first_start=7)
    env = {PROFILES_VARIABLE: str(FASTDDS_PROFILES), "ROS_DOMAIN_ID": "101"}
    first = respawn_environment(env, FASTDDS_PROFILES, ids, tmp_path, "policy_uav1")
    second = respawn_environment(env, FASTDDS_PROFILES, ids, tmp_path, "policy_uav1")
    assert first[PROFILES_VARIABLE] == str(tmp_path / "policy_uav1_participant_7.xml")
    assert second[PROFILES_VARIABLE] == str(tmp_path / "policy_uav1_participant_8.xml")
    assert first["ROS_DOMAIN_ID"] == "101" and env[PROFILES_VARIABLE] == str(FASTDDS_PROFILES)
    own = {PROFILES_VARIABLE: "/etc/mine.xml"}
    assert respawn_environment(own, FASTDDS_PROFILES, ids, tmp_path, "policy_uav1") is own
    assert ids.next() == 9   # a caller's own profile took no ID
