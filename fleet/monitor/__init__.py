"""`sitl monitor`: a live view of every vehicle publishing on the Zenoh network.

model.py folds samples into per-vehicle state (pure), render.py draws it as text (pure), live.py
subscribes over Zenoh and feeds the model (docs/monitor.md).
"""
