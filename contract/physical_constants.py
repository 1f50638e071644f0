"""Physical constants both processes use, each with its source; nothing here is spelled twice."""

STANDARD_GRAVITY_M_S2 = 9.80665     # m/s^2, standard acceleration of gravity (3rd CGPM 1901;
                                    # ISO 80000-3; PX4 CONSTANTS_ONE_G); also 1 g of the milli-g unit
EARTH_RADIUS_M = 6371000.0          # m, PX4 CONSTANTS_RADIUS_OF_EARTH (lib/geo/geo.h), mean sphere
                                    # radius of its map projection

# ICAO standard atmosphere (ICAO Doc 7488; the same figures as the U.S. Standard Atmosphere 1976)
ISA_SEA_LEVEL_PRESSURE_PA = 101325.0     # Pa
ISA_SEA_LEVEL_TEMPERATURE_K = 288.15     # K
ISA_LAPSE_RATE_K_M = 0.0065              # K/m, troposphere
DRY_AIR_GAS_CONSTANT_J_KG_K = 287.05287  # J/(kg K)
