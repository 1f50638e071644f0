"""SI -> MAVLink integer units: rounding, saturation, unknown sentinels."""
import math

from autopilot.mavlink import units as u


def test_deg_e7_rounds_and_saturates():
    assert u.deg_e7(47.3977421) == 473977421
    assert u.deg_e7(-8.5455938) == -85455938
    assert u.deg_e7(1e9) == u.INT32_MAX and u.deg_e7(math.nan) == 0


def test_mm_and_speeds():
    assert u.mm(488.0014) == 488001 and u.mm(-0.0004) == 0
    assert u.cm_s_i16(1.234) == 123 and u.cm_s_i16(-400.0) == u.INT16_MIN and u.cm_s_i16(400.0) == u.INT16_MAX
    assert u.cm_s_u16(math.nan) == u.UINT16_MAX and u.cm_s_u16(-1.0) == 0
    assert u.mm_u32(0.8) == 800 and u.mm_u32(math.nan, unknown=7) == 7


def test_headings_wrap():
    assert u.cdeg_heading(math.radians(-90.0)) == 27000
    assert u.cdeg_heading(math.radians(359.999)) == 0
    assert u.cdeg_heading(math.nan) == u.UINT16_MAX
    assert u.heading_deg_i16(math.radians(-1.0)) == 359 and u.heading_deg_i16(math.radians(359.6)) == 0


def test_battery_units_and_time():
    assert u.mv_u16(12.15) == 12150 and u.mv_u16(math.nan) == u.UINT16_MAX and u.mv_u16(99.0) == 65534
    assert u.ca_i16(10.5) == 1050 and u.ca_i16(math.nan) == -1
    assert u.ms_u32(5_000_999) == 5000 and u.ms_u32(2**32 * 1000 + 7000) == 7
