"""The contract between the processes: what `sitl`, `autopilot` and the fleet tools all agree on
and none owns. It imports none of them (a test checks it).

- ports.py: ports and MAVLink identities of instance i (HIL 4560+i, GCS, API, Zenoh router)
- sitl_keys.py, autopilot_keys.py: the Zenoh key builders of each process
- mavlink_framing.py: MAVLink 1 and 2 frame layout, HIL wire layouts, CRC extras and the CRC
- physical_constants.py: constants with their sources (gravity, earth radius, ISA)
- rate_limited_log.py, kernel_cache.py: the small helpers both processes run
- cli_support.py, zenoh_session.py, toml_fields.py: command line, Zenoh session setup, typed TOML
  readers (docs/architecture.md, "contract package")
"""
