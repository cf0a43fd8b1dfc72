# Command to the servo valve (Rexroth 4WRPEH, +-10 V input).
std_msgs/Header header             # stamp: the sample time this command answers

float64 VOLTAGE_LIMIT = 10.0       # valve input range [V]

float64 voltage                    # command [V], within +-VOLTAGE_LIMIT
