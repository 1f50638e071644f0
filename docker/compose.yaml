# The stack, a Zenoh router and the tools around it, on the host's loopback (docs/docker.md).
#
#   docker compose -f docker/compose.yaml up --build     # zenohd + stack; Ctrl-C stops both
#   docker compose -f docker/compose.yaml run --rm monitor
#   VEHICLES=3 SPEED=2 docker compose -f docker/compose.yaml up
#
# Host networking: every process binds 127.0.0.1 only, exactly as a local `sitl up`, so the
# autopilots' MAVLink reaches a ground station on this machine at UDP 14550 (GCS) and
# 14540+i (API). Linux Docker Engine; Docker Desktop only with its host-networking setting.

x-mavsitl: &mavsitl
  image: mavsitl:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile
  network_mode: host
  init: true

services:
  zenohd:
    # the official router image, the release of the eclipse-zenoh the project is tested with
    image: eclipse/zenoh:1.10.2
    network_mode: host
    init: true
    command: ["--listen", "tcp/127.0.0.1:7447", "--no-multicast-scouting"]

  stack:
    <<: *mavsitl
    command: ["up", "--airframe", "${AIRFRAME:-quad_x}", "--vehicles", "${VEHICLES:-1}",
              "--speed", "${SPEED:-1}", "--zenoh-connect", "tcp/127.0.0.1:7447"]
    depends_on: [zenohd]
    # `sitl up --zenoh-connect` waits for the router; start the stack again should it fail
    restart: on-failure:5
    stop_grace_period: 20s

  monitor:
    <<: *mavsitl
    profiles: [tools]
    command: ["monitor", "--zenoh-connect", "tcp/127.0.0.1:7447"]
    depends_on: [zenohd]
    tty: true

  recorder:
    <<: *mavsitl
    profiles: [tools]
    command: ["record", "--out", "/data/flight.jsonl", "--zenoh-connect", "tcp/127.0.0.1:7447"]
    depends_on: [zenohd]
    volumes:
      - ./recordings:/data
