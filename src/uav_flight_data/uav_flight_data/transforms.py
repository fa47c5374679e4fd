"""``/tf`` and ``/tf_static`` built from the UAVs' odometry, as rosbags messages (no rclpy).

Per UAV ``<ns>``: the static ``map`` -> ``<ns>/odom`` (the origin announced on the latched
``/<ns>/odom_origin``; identity while none is known and the odometry is posed in ``map``) and,
from every odometry message, ``<ns>/odom`` -> ``<ns>/base_link`` (the pose relative to that
origin). ``tf2_msgs`` need not import: the messages come from the rosbags typestore.
"""

from __future__ import annotations

from uav_msgs_py import frames, topics
from uav_flight_data.typestore import STORE

TF = "/tf"
TF_STATIC = "/tf_static"
TF_TYPE = "tf2_msgs/msg/TFMessage"
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
ORIGIN_TYPE = "geometry_msgs/msg/TransformStamped"

_T = STORE.types


def _stamped(stamp, parent: str, child: str, xyz, quaternion=None):
    """A rosbags geometry_msgs/TransformStamped."""
    x, y, z, w = quaternion if quaternion is not None else (0.0, 0.0, 0.0, 1.0)
    return _T["geometry_msgs/msg/TransformStamped"](
        header=_T["std_msgs/msg/Header"](stamp=_T["builtin_interfaces/msg/Time"](stamp.sec, stamp.nanosec),
                                         frame_id=parent),
        child_frame_id=child,
        transform=_T["geometry_msgs/msg/Transform"](
            translation=_T["geometry_msgs/msg/Vector3"](*map(float, xyz)),
            rotation=_T["geometry_msgs/msg/Quaternion"](float(x), float(y), float(z), float(w))))


class TfBuilder:
    """Turns odometry and origin messages (CDR bytes) into serialized TFMessages."""

    def __init__(self) -> None:
        self.origins: dict[str, tuple[float, float, float]] = {}   # <ns>/odom -> origin in map
        self.static: dict[str, object] = {}                        # <ns>/odom -> its transform
        self.skipped = 0   # odometry posed in <ns>/odom before its origin was heard

    def on_origin(self, topic: str, data: bytes) -> list[tuple[str, bytes]]:
        """A ``/<ns>/odom_origin`` message: the new ``/tf_static`` (every static transform)."""
        index = topics.parse_uav_topic(topic, topics.ODOM_ORIGIN)
        if index is None:
            return []
        msg = STORE.deserialize_cdr(data, ORIGIN_TYPE)
        odom = frames.odom_frame(index)
        if frames.normalise(msg.child_frame_id) != odom:
            return []
        t = msg.transform.translation
        self.origins[odom] = (t.x, t.y, t.z)
        return self._set_static(odom, msg.header.stamp)

    def on_odometry(self, topic: str, data: bytes) -> list[tuple[str, bytes]]:
        """A ``/<ns>/odom`` message: its ``/tf`` (and a first ``/tf_static`` for that UAV)."""
        index = topics.parse_uav_topic(topic, topics.ODOM)
        if index is None:
            return []
        msg = STORE.deserialize_cdr(data, ODOMETRY_TYPE)
        odom, pose_frame = frames.odom_frame(index), frames.normalise(msg.header.frame_id)
        origin = self.origins.get(odom)
        if pose_frame == frames.MAP_FRAME:
            offset = origin or (0.0, 0.0, 0.0)
        elif pose_frame == odom and origin is not None:
            offset = (0.0, 0.0, 0.0)
        else:
            self.skipped += 1
            return []
        out = [] if odom in self.static else self._set_static(odom, msg.header.stamp)
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        tf = _stamped(msg.header.stamp, odom, frames.base_link(index),
                      (p.x - offset[0], p.y - offset[1], p.z - offset[2]), (q.x, q.y, q.z, q.w))
        out.append((TF, bytes(STORE.serialize_cdr(_T[TF_TYPE](transforms=[tf]), TF_TYPE))))
        return out

    def _set_static(self, odom: str, stamp) -> list[tuple[str, bytes]]:
        self.static[odom] = _stamped(stamp, frames.MAP_FRAME, odom, self.origins.get(odom, (0.0, 0.0, 0.0)))
        msg = _T[TF_TYPE](transforms=[self.static[k] for k in sorted(self.static)])
        return [(TF_STATIC, bytes(STORE.serialize_cdr(msg, TF_TYPE)))]
