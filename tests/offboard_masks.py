"""The SET_POSITION_TARGET_* type_masks a client sends, as MAVSDK's offboard plugin builds them
(MAVSDK src/mavsdk/plugins/offboard/offboard_impl.cpp), from the autopilot's own groups of
POSITION_TARGET_TYPEMASK bits (autopilot/mavlink/setpoint_messages.py): one definition for the
unit, closed-loop and integration tests."""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink.setpoint_messages import IGNORE_ACCEL, IGNORE_POS, IGNORE_VEL

IGNORE_YAW = mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
IGNORE_YAW_RATE = mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
POS_ONLY = IGNORE_VEL | IGNORE_ACCEL | IGNORE_YAW_RATE                 # set_position_ned (2552)
VEL_ONLY = IGNORE_POS | IGNORE_ACCEL | IGNORE_YAW_RATE                 # set_velocity_ned
ACC_ONLY = IGNORE_POS | IGNORE_VEL | IGNORE_YAW | IGNORE_YAW_RATE      # set_acceleration_ned (heading held)
VEL_BODY_YAWRATE = IGNORE_POS | IGNORE_ACCEL | IGNORE_YAW              # set_velocity_body (a yaw rate, no yaw)
