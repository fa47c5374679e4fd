"""The networks and their inputs: features, the torch networks and their model files, numpy and
ONNX inference, export, and the replay memory the SINR network learns from."""
