"""The navigator: the setpoint each flight task flies (navigator.py dispatches, one update per
iteration). One module per task: takeoff, hold (loiter), land, rtl, reposition; mission and
offboard tasks go here too. rally.py picks Return's destination among home and the rally
points. carrot.py holds the moving-target motion they share, track.py the
targets they hand on, setpoint_writer.py the one reused Setpoint they fill."""
