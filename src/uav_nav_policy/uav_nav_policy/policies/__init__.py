"""The navigation policies behind the registry (``uav-eval --policy`` and the node's ``variant``),
with the lookahead's parts: routing, velocity filter, actions, the paper's reward, the value prior."""
