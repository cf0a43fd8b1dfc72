# Every term the controller computed in one period, so that a bag explains itself.
# Fields a law does not compute are NaN (e.g. the VDC terms under PID).
std_msgs/Header header             # stamp: the sample time of the measurement used

uint8 LAW_PID = 0
uint8 LAW_VDC = 1
uint8 LAW_VDC_BSI = 2
uint8 LAW_VDC_ADAPTIVE = 3
uint8 PLACEMENT_NONE = 0
uint8 PLACEMENT_VALVE = 1
uint8 PLACEMENT_MOTION = 2

uint8 law                          # LAW_* [-]
uint8 bsi_placement                # PLACEMENT_* [-]
uint64 tick                        # control period index since start [-]

# Input supervision (vdc_controller.supervisor). While the encoder or pressures are stale, or
# an input of the period was NaN/inf, the law is held and the valve gets 0 V.
uint16 FAULT_STALE_ENCODER = 1
uint16 FAULT_STALE_PRESSURES = 2
uint16 FAULT_NONFINITE_INPUT = 4
uint16 FAULT_ANGLE_RANGE = 8
uint16 FAULT_PRESSURE_RANGE = 16
uint16 faults                      # FAULT_* bits of this period [-]
bool law_held                      # the law did not run this period; command = 0 V [-]
uint64 rejected_inputs             # NaN/inf input messages rejected since start [-]
uint64 stale_events                # transitions into the stale state since start [-]

# Tracking.
float64 reference_angle            # theta_d [rad]
float64 measured_angle             # theta [rad]
float64 error                      # theta_d - theta [rad]
float64 velocity_estimate          # Harrison-Stoten theta_dot (4.1) [rad/s]

# VDC terms (chapter 3).
float64 required_velocity          # w_r (2.7.3) [rad/s]
float64 required_acceleration      # w_r_dot [rad/s^2]
float64 required_torque            # tau_r incl. friction compensation (3.59) [N m]
float64 required_force             # f_pr (3.23) [N]
float64 pressure_force             # f_p = A_A p_A - A_B p_B [N]
float64 required_force_rate        # f_pr_dot [N/s]
float64 flow_function              # u_fd (3.60) [m^2/s]
bool valve_inverse_feasible        # (3.65)-(3.66) held [-]

# PID terms (4.3).
float64 p_term                     # k_P e [V]
float64 i_term                     # k_I integral(e) [V]
float64 d_term                     # k_D e_dot [V]

# Command.
float64 command_before_inverse     # u_d, before the backlash inverse [V]
float64 command                    # v, sent to the valve [V]
bool saturated                     # command clamped at the valve limit [-]

# Adaptive estimates.
float64[3] theta_b                 # backlash inverse (m c_r, m, m c_l) [V, -, V] (valve) or [deg, -, deg] (motion); NaN without inverse
float64 backlash_offset            # motion-placement piston lead [rad]
float64[11] estimates              # VDC estimates: J [kg m^2], mgl [N m], T_C [N m], b [N m s/rad], 1/beta [1/Pa], A_A, A_B [m^2], c_p1, c_n1, c_p2, c_n2 [m^3/(s V sqrt(Pa))]

# Loop timing (wall clock).
float64 period                     # time since the previous measurement was handled [s]
float64 jitter                     # period - nominal control period [s]
float64 latency                    # measurement received -> command published [s]
