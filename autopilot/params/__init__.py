"""The autopilot's parameters: the definitions and the table gathered from every owner
(definitions.py), the store one instance reads and sets (store.py), its persistence
(storage.py) and the Markdown docs (markdown.py; `python -m autopilot.params --markdown`).
The MAVLink parameter protocol is autopilot/mavlink/param_protocol.py."""
