"""Fleet load: a whole stack of --vehicles at --speed, recorded and monitored for --duration.

    python bench/fleet_load.py [--vehicles 10] [--speed 1] [--duration 60]
    python -m bench.fleetbench ...          (the same, from the repository root)

Starts the stack in this process (fleet.stack.Stack: the Zenoh router runs here, the simulators
and autopilots are children) on its own router endpoint and ports (--port-offset), then runs
`sitl record` (all keys) and `sitl monitor --json` as subprocesses for --duration wall seconds
and prints:
- per key kind (sitl/truth, autopilot/status, ... and any other key that appears) the message
  rate per vehicle, min / median / max over the vehicles, against the nominal rate (the
  publishers' own constants) times --speed, and the seq gaps (drops) in the recording;
- total messages per second;
- the monitor's view: vehicles seen, its refresh rate, the age of the newest sample, its rates;
- each simulator's real-time factor (sim time advanced / wall time, from truth time_usec);
- CPU use of the whole process tree by role, from /proc, and of the whole machine (so a
  machine loaded by something else shows);
- the per-step costs the simulators and autopilots logged as they stopped (their JSON
  step-costs line, contract/step_costs.py);
- one PASS / FAIL line per target. Exit 0 when every target passes, 1 otherwise, 2 for bad
  options or a stack that does not start.
Not a test: figures for docs/benchmarks.md.

Modules, one job each: cli (options, main), measure (the run: stack, recorder, monitor, CPU
window), children (the recorder and monitor subprocesses), cpu (/proc accounting),
key_kinds (key forms, nominal rates), key_counter (keys counted in process), monitor_watch
(the monitor's JSON snapshots), recording_figures (rates and gaps from the recording),
step_costs (the processes' exit JSON lines), report (printed lines), verdicts (PASS / FAIL).
"""
