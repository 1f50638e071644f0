"""Plans the vehicle keeps (mission, geofence, rally points) and the mission's progress.

items.py: MissionItem, one item as MISSION_ITEM_INT carries it; checks.py: what an item and a
plan must satisfy (the MAV_MISSION_RESULT of each refusal); plans.py: Plan and PlanStore (one
plan per type, persisted per instance, plan_file.py); progress.py: MissionProgress, the current
item and mission state the mission executor moves and the MAVLink side reports.
"""
