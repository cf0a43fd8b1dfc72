# Pressures of the actuator's hydraulic circuit, gauge (tank = 0 Pa), as the Trafag NAH
# 8253 transmitters report them (thesis 4.1): 0-250 bar, 0.25 bar resolution.
std_msgs/Header header             # stamp: sample time; frame_id: unused

float64 SENSOR_RANGE_MAX = 25000000.0   # transmitter full scale [Pa]
float64 RESOLUTION = 25000.0            # transmitter resolution [Pa]

float64 supply                     # p_s, supply line [Pa]
float64 chamber_a                  # p_A, chamber A [Pa]
float64 chamber_b                  # p_B, chamber B [Pa]
