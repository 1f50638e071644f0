"""Code both `sitl` and `autopilot` need; neither imports the other, both may import this.

Nothing here knows of physics, estimation or control: command-line support, the Zenoh session
setup and typed TOML field readers (docs/architecture.md, "mavsitl_common package").
"""
