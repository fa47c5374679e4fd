"""The harness's own entries in the policy registry, added on import: the privileged ``oracle``
(it reads the coverage map; never a UAV's policy) and agents trained with stable-baselines3."""

from uav_nav_policy.policies.registry import register
from uav_harness.oracle import OraclePolicy
from uav_harness.sb3_policy import ALGORITHMS, sb3_factory

register("oracle", lambda **_: OraclePolicy())
for _name in ALGORITHMS:
    register(_name, sb3_factory(_name))
