# Desired shaft motion at header.stamp (trajectory_gen).
std_msgs/Header header             # stamp: the time the reference is for

float64 angle                      # theta_d [rad]
float64 velocity                   # theta_d_dot [rad/s]
float64 acceleration               # theta_d_ddot [rad/s^2]

uint8 LIMITED_ANGLE = 1
uint8 LIMITED_VELOCITY = 2
uint8 LIMITED_ACCELERATION = 4
uint8 limited                      # LIMITED_* bits: limits.* clipped this sample [-]
