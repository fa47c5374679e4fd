"""A subscription that hands its callback each message's serialized bytes and its publisher's GID
(ROS-dependent).

rclpy 7 (Jazzy) drops ``rmw_message_info_t.publisher_gid``: its message info carries timestamps
and sequence numbers only. This waitable wraps an rcl subscription that no executor takes from,
and takes with ``rcl_take_serialized_message`` through ctypes, which fills the whole message info.
Both of rclpy's executors (the wait-set one and the EventsExecutor) run it like any waitable.
"""

from __future__ import annotations

import ctypes
import traceback
from typing import Callable

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.type_support import check_is_valid_msg_type
from rclpy.waitable import NumberOfEntities, Waitable

GID_SIZE = 16
"""``RMW_GID_STORAGE_SIZE`` in Jazzy's rmw (``rmw/types.h``)."""

RCL_RET_OK = 0
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401


class _Allocator(ctypes.Structure):
    _fields_ = [("allocate", ctypes.c_void_p), ("deallocate", ctypes.c_void_p),
                ("reallocate", ctypes.c_void_p), ("zero_allocate", ctypes.c_void_p),
                ("state", ctypes.c_void_p)]


class _SerializedMessage(ctypes.Structure):  # rcutils_uint8_array_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("buffer_length", ctypes.c_size_t),
                ("buffer_capacity", ctypes.c_size_t), ("allocator", _Allocator)]


class _Gid(ctypes.Structure):
    _fields_ = [("implementation_identifier", ctypes.c_char_p), ("data", ctypes.c_uint8 * GID_SIZE)]


class _MessageInfo(ctypes.Structure):
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64),
                ("reception_sequence_number", ctypes.c_uint64),
                ("publisher_gid", _Gid), ("from_intra_process", ctypes.c_bool)]


def _load_rcl():
    """librcl and librcutils as this process already loaded them (rclpy's extension links both)."""
    rcl, rcutils = ctypes.CDLL("librcl.so"), ctypes.CDLL("librcutils.so")
    rcutils.rcutils_get_default_allocator.restype = _Allocator
    rcutils.rcutils_uint8_array_init.argtypes = [ctypes.POINTER(_SerializedMessage), ctypes.c_size_t,
                                                 ctypes.POINTER(_Allocator)]
    rcutils.rcutils_uint8_array_fini.argtypes = [ctypes.POINTER(_SerializedMessage)]
    rcl.rcl_take_serialized_message.argtypes = [ctypes.c_void_p, ctypes.POINTER(_SerializedMessage),
                                                ctypes.POINTER(_MessageInfo), ctypes.c_void_p]
    rcl.rcl_take_serialized_message.restype = ctypes.c_int32
    return rcl, rcutils


_LIBS = None


def _libs():
    global _LIBS
    if _LIBS is None:
        _LIBS = _load_rcl()
    return _LIBS


Callback = Callable[[bytes, bytes], None]
"""``callback(serialized message, publisher GID)``."""


class SourcedSubscription(Waitable):
    """Calls ``callback(cdr_bytes, publisher_gid)`` for every message on ``topic``."""

    def __init__(self, node: Node, msg_type, topic: str, qos: QoSProfile, callback: Callback):
        super().__init__(node.default_callback_group)
        self.callback = callback
        check_is_valid_msg_type(msg_type)  # imports its C type support
        with node.handle:
            self.handle = _rclpy.Subscription(node.handle, msg_type, topic, qos.get_c_qos_profile())
        self.topic = self.handle.get_topic_name()
        rcl, rcutils = _libs()
        self._take = rcl.rcl_take_serialized_message
        self._buffer = _SerializedMessage()
        allocator = rcutils.rcutils_get_default_allocator()
        if rcutils.rcutils_uint8_array_init(ctypes.byref(self._buffer), 256, ctypes.byref(allocator)):
            raise MemoryError(f"{self.topic}: cannot allocate a message buffer")
        self._info = _MessageInfo()
        self._node = node
        node.add_waitable(self)

    # --- Waitable ------------------------------------------------------------------------------
    def __enter__(self):
        self.handle.__enter__()

    def __exit__(self, t, v, tb):
        self.handle.__exit__(t, v, tb)

    def get_num_entities(self) -> NumberOfEntities:
        return NumberOfEntities(num_subs=1)

    def add_to_wait_set(self, wait_set) -> None:
        wait_set.add_subscription(self.handle)

    def is_ready(self, wait_set) -> bool:
        return self.handle.pointer in wait_set.get_ready_entities("subscription")

    def take_data(self) -> list[tuple[bytes, bytes]]:
        """Every message waiting now (a wake-up may stand for several)."""
        taken = []
        while self._node.context.ok():   # a stop that shut the context down leaves the rest
            with self.handle:
                ret = self._take(self.handle.pointer, ctypes.byref(self._buffer),
                                 ctypes.byref(self._info), None)
            if ret != RCL_RET_OK:
                break
            data = ctypes.string_at(self._buffer.buffer, self._buffer.buffer_length)
            taken.append((data, bytes(self._info.publisher_gid.data)))
        return taken

    async def execute(self, taken_data: list[tuple[bytes, bytes]]) -> None:
        for data, gid in taken_data:
            try:
                self.callback(data, gid)
            except Exception:  # noqa: BLE001 - reported with its traceback; the node goes on
                # rclpy 7.1's EventsExecutor ends the process with SIGSEGV when a waitable's task
                # raises (ros2/rclpy#1641, its one-node error path): the error is logged here
                self._node.get_logger().error(f"{self.topic}: a message's callback failed:\n"
                                              f"{traceback.format_exc()}")

    def destroy(self) -> None:
        """Remove from the node and free the rcl subscription and the buffer."""
        self._node.remove_waitable(self)
        self.handle.destroy_when_not_in_use()
        _libs()[1].rcutils_uint8_array_fini(ctypes.byref(self._buffer))


def publisher_names(node: Node, topic: str) -> dict[bytes, str]:
    """Each publisher on ``topic``: its GID -> the fully qualified name of the node that owns it
    (``/uav0/policy_node``), from the ROS graph."""
    names = {}
    for info in node.get_publishers_info_by_topic(topic):
        ns = info.node_namespace.rstrip("/")
        names[bytes(info.endpoint_gid[:GID_SIZE])] = f"{ns}/{info.node_name}"
    return names
