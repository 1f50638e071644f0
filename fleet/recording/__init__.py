"""Recording Zenoh telemetry to a JSON Lines file and drawing it (`sitl record`, `sitl plot`).

File format (docs/recording.md): line 1 is a header object {"format": FORMAT_NAME, "version",
"started_wall_s", "keys"}; every further line is one received sample
{"key", "recv_wall_s", "payload"} with the publisher's JSON payload verbatim.

`sitl plot` also draws MAVLink telemetry logs (.tlog, fleet/recording/tlog_reader.py); both
kinds of file become one FlightData (fleet/recording/flight_data.py) that the figure draws.
"""

FORMAT_NAME = "mavsitl-recording"
FORMAT_VERSION = 1
